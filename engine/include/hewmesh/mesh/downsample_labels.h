// downsample_labels: a coarser label grid for meshing that keeps every label's volume. The result's voxel
// (i,j,k) covers source voxels [step·i, step·i + step) per axis (partial blocks at the far border vote over
// what they have); its transform keeps the world frame: voxel centres move to the block centres and the
// spacing grows by `step`. Each block first takes its majority label (ties go to the lowest label;
// background counts like any label). A majority vote alone biases volumes (thin CSF vanishes, ties favour
// one side: on a brain segmentation CSF and WM move by several percent, more at larger steps), so with
// keep_volumes the mixed blocks are then re-voted. A label short of volume by more than half a coarse
// voxel takes a block from the nearest label with as much too much, directly ("block b, majority a, takes
// its minority label l") or along a chain of such changes (white matter from background through grey
// matter); each link uses its best candidate first (fewest votes short of the majority, then most face
// neighbours already l), and each block changes at most once. So every label ends within half a coarse
// voxel of its source volume unless no chain of mixed blocks reaches it (the part of a partial block past
// the source's far border counts for the block's majority label). step = 1 returns a copy. Used by `hewmesh run --mesh-step` to
// bound the element count on 1 mm brains (a uniform dual-contoured brain at 1 mm has ~3·10^7 tets).
#pragma once
#include <hewmesh/volume.h>

#include <array>

namespace hewmesh::mesh {

struct DownsampleLabelsReport {
  int64_t revoted_blocks = 0;  // blocks given a label other than their majority to keep volumes
};

LabelVolume downsample_labels(const LabelVolume& labels, int step, bool keep_volumes = true,
                              DownsampleLabelsReport* report = nullptr);
// The same with a step per axis (blocks of steps[0] × steps[1] × steps[2] source voxels).
LabelVolume downsample_labels(const LabelVolume& labels, const std::array<int, 3>& steps, bool keep_volumes = true,
                              DownsampleLabelsReport* report = nullptr);

// The per-axis steps that make cells of `step` × the grid's finest spacing, as near cubes as whole voxels
// allow: round(step × finest / spacing) per axis, in 1..16. Isotropic voxels: step on every axis; a
// 1 × 1 × 3 mm scan at step 3: 3, 3, 1 (3 mm cubes, where step 3 on every axis would give 3 × 3 × 9 mm).
std::array<int, 3> isotropic_steps(const Grid& grid, int step);

}  // namespace hewmesh::mesh
