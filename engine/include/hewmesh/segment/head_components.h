// Connected components of a voxel mask and hole filling, for the head model's layer rules.
//   Face connectivity (6 neighbours) or full connectivity (26 neighbours, faces, edges and corners).
//   Masks: grid.voxel_count() bytes, x fastest, non-zero = in the set (head_distance.h's Mask).
// Every function throws Error(InvalidInput) if a mask's size differs from the grid's voxel count.
#pragma once
#include <hewmesh/segment/head_distance.h>

#include <cstdint>
#include <span>
#include <vector>

namespace hewmesh::segment {

enum class Connectivity { Face = 6, Full = 26 };

struct Components {
  std::vector<int32_t> id;    // per voxel: its component, numbered 0.. in scan order of first voxels; −1 outside
  std::vector<int64_t> size;  // voxels per component
  int32_t largest() const;    // the component with the most voxels (the first of equals); −1 if none
};

Components label_components(const Grid& grid, std::span<const uint8_t> mask, Connectivity c = Connectivity::Face);

// The largest component of `mask` (empty mask: empty result).
Mask largest_component(const Grid& grid, std::span<const uint8_t> mask, Connectivity c = Connectivity::Face);

// The components of `mask` that contain at least one voxel of `seeds` (a reconstruction by dilation).
Mask components_touching(const Grid& grid, std::span<const uint8_t> mask, std::span<const uint8_t> seeds,
                         Connectivity c = Connectivity::Face);

// `mask` with every hole filled: the face-connected components of its complement that do not reach the
// grid's border join the mask.
Mask fill_holes(const Grid& grid, std::span<const uint8_t> mask);

// `mask` with its holes filled slice by slice, in the slices normal to each axis of `axes` (bit a for
// axis a), the union of the fills: a 2D hole is a 4-connected background region of a slice that does not
// reach the slice's border. Fills cavities that open to the grid's border through another axis (a head
// cut at the neck).
Mask fill_holes_in_slices(const Grid& grid, std::span<const uint8_t> mask, unsigned axes = 7);

}  // namespace hewmesh::segment
