// The hexahedral side of `hewmesh mesh`, `hewmesh quality` and `hewmesh check` (cmd_mesh.cpp dispatches
// on --type hex and on the cells a mesh file holds): hex meshing by mesh::mesh_hex (dual contouring,
// pillowing, boundary smoothing, scaled-Jacobian optimisation), its report, and the hex quality and
// invariant reports of a hex mesh read back.
#pragma once
#include <hewmesh/core/material_contacts.h>
#include <hewmesh/hex_mesh.h>
#include <hewmesh/io/mesh_io.h>
#include <hewmesh/volume.h>

#include <string>
#include <vector>

#include "commands.h"
#include "flow_options.h"

namespace hewmesh::tool {

struct MeshHexOptions {
  std::string in, out, report;
  bool pillow = true;
  bool repair = true;
  bool mesh_background = false;
  double mass_centre_weight = 0.25;
  bool adaptive = false;   // voxel cubes at interfaces, coarser cubes inside, by adaptive_scheme:
  std::string adaptive_scheme = "sheets";  // "sheets": mesh_hex_adaptive, up to 3^adaptive_levels voxels;
                                           // "octree": mesh_hex_octree (2:1), up to 2^adaptive_levels voxels
  int adaptive_levels = 2;
  FlowOptions flow{"none"};  // --flow: GHO smoothing of the interfaces after meshing (volumes restored, no inversion)
  int step = 1;                        // --step the labels were downsampled by (for the report)
  const LabelVolume* source = nullptr;  // with step > 1: the labels before, whose voxels the volumes are against
  io::MeshWriteOptions write;           // --tissues, --tags: how the mesh file names the tissues
  std::vector<core::MaterialPair> forbidden;  // --head: label pairs the hex repair keeps apart
};

void mesh_hex_command(const GlobalOptions& g, const LabelVolume& labels, const MeshHexOptions& o);
void quality_hex_command(const std::string& in, const HexMesh& m, bool as_json);
void check_hex_command(const std::string& in, const HexMesh& m, bool as_json);

}  // namespace hewmesh::tool
