// GHO smoothing of a hex mesh's material interfaces and outer boundary (the quad version of
// smooth_interfaces.h). Each interface quad (kept once, oriented out of the larger label; boundary quads of
// non-background hexes as {m, 0}) is split into two triangles (a, b, c), (a, c, d) for the flow, which is
// evaluated on those triangles; the quads' vertices are the triangles' vertices, so the hex mesh follows
// exactly. Interior vertices then relax towards their edge neighbours' centroid, a move accepted only if
// no incident hex's smallest corner Jacobian drops below min(its value before, min_volume_fraction × its
// input value) (halved up to 4 times); surface vertices of a hex still inverted are pulled back towards
// their input positions. For gho and gho-iso (preserve_volume) the per-material hex volumes are then
// restored by minimum-norm normal offsets of the interface patches (as correct_volumes, a few rounds, each
// move accepted only if no hex drops below min(its value, min_volume_fraction × its input value)): the pull-back is not volume preserving, and on thin
// pillowed layers it moves many vertices (ch2bet at 3 mm: 34 346 pulled back, CSF −1.14% without this).
// Topology never changes. inverted counts hexes with a corner Jacobian ≤ 0.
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
