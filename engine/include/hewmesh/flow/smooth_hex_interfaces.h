// GHO smoothing of a hex mesh's material interfaces and outer boundary (the quad version of
// smooth_interfaces.h). Each interface quad (kept once, oriented out of the larger label; boundary quads of
// non-background hexes as {m, 0}) is split into two triangles (a, b, c), (a, c, d) for the flow, which is
// evaluated on those triangles; the quads' vertices are the triangles' vertices, so the hex mesh follows
// exactly. Interior vertices then relax towards their edge neighbours' centroid, a move accepted only if
// no incident hex's smallest corner Jacobian drops below min(its value before, min_volume_fraction × its
// input value) (halved up to 4 times); surface vertices of a hex still inverted are pulled back towards
// their input positions. Topology never changes. inverted counts hexes with a corner Jacobian ≤ 0.
#pragma once
#include <hewmesh/flow/smooth_interfaces.h>
#include <hewmesh/hex_mesh.h>

#include <functional>

namespace hewmesh {

InterfaceSurface extract_hex_interfaces(const HexMesh& mesh);
std::map<uint16_t, double> hex_material_volumes(const HexMesh& mesh);
SmoothInterfacesReport smooth_hex_interfaces(HexMesh& mesh, const SmoothInterfacesParams& params = {});
// The same with a ready-made surface flow (the GPU driver plugs in here).
using SurfaceFlowFn = std::function<GhoFlowReport(SurfaceMesh&, const GhoFlowParams&)>;
SmoothInterfacesReport smooth_hex_interfaces_with(HexMesh& mesh, const SmoothInterfacesParams& params, const SurfaceFlowFn& flow);

}  // namespace hewmesh
