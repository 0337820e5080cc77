// tet_mesh_size: how many tets dual_contour_tet (dual_contour_tet.h) makes of a label volume, counted from
// its grid edges before any tet is made, and what that holds in memory, so that a mesh that would not fit
// is refused before the work instead of failing an allocation part way.
//
// Per grid edge (two face-adjacent voxel centres): 4 tets when both ends are meshed with one label (the
// edge's diamond, one tet per surrounding face), 8 when their labels differ (two pyramid halves per face),
// 4 when only one end is meshed (its half). The topology repairs (bridged faces, extruded cells) and the
// grid border add a few percent: on ch2bet's labels at 1 mm the count is 23.07 M against the mesh's
// 24.23 M (−4.8%), on nested spheres 0–4.7% under, so the estimate is scaled by kTetCountMargin. On
// label noise (many cells whose materials are not disks, which the repair extrudes) it is up to 21%
// under (tests/engine/mesh/test_tet_mesh_size.cpp): a refusal there errs on letting a mesh through.
#pragma once
#include <hewmesh/volume.h>

#include <cstdint>

namespace hewmesh::mesh {

inline constexpr double kTetCountMargin = 1.1;

// Peak memory of `hewmesh mesh` per output tet, bytes: labels to tets to the written file (measured on
// ch2bet's labels: 78.5 at 24.2 M tets, step 1), and with the flow and the quality improvement after it
// (289 at step 2: 1.16 GB for 4.1 M tets, 4.6 M after the improvement).
inline constexpr double kMeshBytesPerTet = 80;
inline constexpr double kMeshImprovedBytesPerTet = 300;

struct TetMeshSize {
  int64_t meshed_voxels = 0;  // voxels of a meshed label
  int64_t edge_tets = 0;      // the count from the grid edges
  int64_t bridged_faces = 0;  // grid faces whose diagonal corners share a label the other two lack
  int64_t tets = 0;           // edge_tets × kTetCountMargin, rounded up
};

// labels: the meshing grid (after any downsampling); mesh_background as DualContourTetParams's.
TetMeshSize estimate_tet_mesh_size(const LabelVolume& labels, bool mesh_background = false);

}  // namespace hewmesh::mesh
