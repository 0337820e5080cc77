// The hexahedral side of `hewmesh mesh`, `hewmesh quality` and `hewmesh check` (cmd_mesh.cpp dispatches
// on --type hex and on the cells a mesh file holds): hex meshing by mesh::mesh_hex (dual contouring,
// pillowing, boundary smoothing, scaled-Jacobian optimisation), its report, and the hex quality and
// invariant reports of a hex mesh read back.
#pragma once
#include <hewmesh/hex_mesh.h>
#include <hewmesh/volume.h>

#include <string>

#include "commands.h"
#include "mesh_postprocess.h"

namespace hewmesh::tool {

struct MeshHexOptions {
  std::string in, out, report;
  bool pillow = true;
  bool repair = true;
  bool mesh_background = false;
  double mass_centre_weight = 0.25;
  bool adaptive = false;   // mesh_hex_adaptive: voxel cubes at interfaces, up to 3^adaptive_levels voxels inside
  int adaptive_levels = 2;
  FlowOptions flow{"none"};  // --flow: GHO smoothing of the interfaces after meshing (volumes restored, no inversion)
};

void mesh_hex_command(const GlobalOptions& g, const LabelVolume& labels, const MeshHexOptions& o);
void quality_hex_command(const std::string& in, const HexMesh& m, bool as_json);
void check_hex_command(const std::string& in, const HexMesh& m, bool as_json);

}  // namespace hewmesh::tool
