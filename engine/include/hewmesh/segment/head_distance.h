// Exact Euclidean distance transform of a voxel mask and the morphology built on it (dilation,
// erosion, closing, opening by a ball of a radius in millimetres), for the head model's layer rules.
// The transform is the separable lower envelope of parabolas of Felzenszwalb & Huttenlocher
// ("Distance transforms of sampled functions", Theory of Computing 8, 2012), one pass per axis, with the
// grid's spacing on each axis, so anisotropic voxels (1 × 1 × 3 mm) get true millimetre distances.
// Distances are between voxel centres.
//
// Masks: grid.voxel_count() bytes, x fastest, non-zero = in the set.
#pragma once
#include <hewmesh/volume.h>

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace hewmesh::segment {

using Mask = std::vector<uint8_t>;

// Squared distance in mm² from each voxel centre to the nearest voxel centre of `target` (0 on target);
// +infinity everywhere when target is empty. Throws Error(InvalidInput) if target.size() differs from
// the grid's voxel count.
std::vector<float> squared_distance_to(const Grid& grid, std::span<const uint8_t> target);

// The voxels within radius_mm (≥ 0) of `mask` (a ball dilation; radius 0 returns the mask).
Mask dilate(const Grid& grid, std::span<const uint8_t> mask, double radius_mm);
// The voxels of `mask` farther than radius_mm from every voxel outside it (a ball erosion). Voxels
// outside the grid do not count as outside: a mask that fills the grid stays whole.
Mask erode(const Grid& grid, std::span<const uint8_t> mask, double radius_mm);
// Dilation then erosion (fills gaps narrower than 2·radius) and erosion then dilation (removes parts
// thinner than 2·radius), by a ball of radius_mm.
Mask close(const Grid& grid, std::span<const uint8_t> mask, double radius_mm);
Mask open(const Grid& grid, std::span<const uint8_t> mask, double radius_mm);

}  // namespace hewmesh::segment
