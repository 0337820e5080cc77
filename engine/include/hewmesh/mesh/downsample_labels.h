// downsample_labels: a coarser label grid for meshing, by majority vote over blocks of step³ voxels
// (ties go to the lowest label; background counts like any label). The result's voxel (i,j,k) covers
// source voxels [step·i, step·i + step) per axis (partial blocks at the far border vote over what they
// have); its transform keeps the world frame: voxel centres move to the block centres and the spacing
// grows by `step`. step = 1 returns a copy. Used by `hewmesh run --mesh-step` to bound the element count
// on 1 mm brains (a uniform dual-contoured brain at 1 mm has ~3·10^7 tets).
#pragma once
#include <hewmesh/volume.h>

namespace hewmesh::mesh {

LabelVolume downsample_labels(const LabelVolume& labels, int step);

}  // namespace hewmesh::mesh
