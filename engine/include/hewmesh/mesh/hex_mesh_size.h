// hex_mesh_size: how many hexes mesh_hex (mesh_hex.h) makes of a label volume, counted before any hex is
// made, and what that holds in memory, so that a hex mesh that would not fit is refused before the work
// (as tet_mesh_size.h does for tets).
//
// One hex per meshed voxel, and with pillowing (pillow_hex.h) one pillow hex per boundary quad of each
// material: per voxel face between two labels, one for each meshed side; per face of a meshed voxel on
// the grid's border, one. The manifold repair relabels a few voxels first: on ch2bet's labels at 1 mm the
// count is 2,858,871 against the mesh's 2,834,441 (+0.9%); tests/engine/mesh/test_hex_mesh_size.cpp.
#pragma once
#include <hewmesh/volume.h>

#include <cstdint>

namespace hewmesh::mesh {

// Peak memory of `hewmesh mesh --type hex` per output hex, bytes, the labels' own memory included
// (measured on ch2bet's labels at step 1, 2.83 M hexes: 410 plain, peak 1.14 GB; 531 with --flow gho,
// 1.47 GB; the per-hex slope between steps 2 and 1 is 386 and 504).
inline constexpr double kMeshBytesPerHex = 420;
inline constexpr double kMeshSmoothedBytesPerHex = 540;

struct HexMeshSize {
  int64_t meshed_voxels = 0;   // voxels of a meshed label: one hex each
  int64_t pillow_quads = 0;    // boundary quads a pillow hex goes on (0 without pillowing)
  int64_t hexes = 0;           // the sum
};

// labels: the meshing grid (after any downsampling); mesh_background and pillow as MeshHexParams's.
HexMeshSize estimate_hex_mesh_size(const LabelVolume& labels, bool mesh_background = false, bool pillow = true);

}  // namespace hewmesh::mesh
