// enclosure_counts: how enclosed each voxel is by a wall (the skull in a CT): for each of the 26
// directions of the voxel grid (faces, edges and corners), whether the ray from the voxel's centre in
// that direction meets a `wall` voxel before an `escape` voxel or the grid's border. Inside a skull
// almost every ray meets bone, even next to a gap in it (a suture, a thin or partial-volume patch of the
// vault, a small foramen only lets a few rays out); outside it about half the rays leave the head
// directly. Unlike a hole fill, a few gaps do not let the inside out. Each direction is one sweep of the
// grid (O(26 n)).
//   wall, escape: grid.voxel_count() flags (a voxel in both counts as wall).
// Returns per voxel the number of directions (0..26) whose ray meets the wall first; wall voxels get 26.
// Throws Error(InvalidInput) if a mask's size differs from the grid's voxel count.
#pragma once
#include <hewmesh/segment/head_distance.h>

#include <cstdint>
#include <span>
#include <vector>

namespace hewmesh::segment {

std::vector<uint8_t> enclosure_counts(const Grid& grid, std::span<const uint8_t> wall, std::span<const uint8_t> escape);

}  // namespace hewmesh::segment
