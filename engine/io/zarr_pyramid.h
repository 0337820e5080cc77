// Internal to engine/io: the coarser levels of an OME-Zarr pyramid. Each halves every axis (ceil): coarse
// voxel (i,j,k) is the 2×2×2 block of fine voxels (2i..2i+1, 2j..2j+1, 2k..2k+1) that lie inside the
// volume (fewer at an odd edge). The grids carry dims only; the writer derives each level's transform.
#pragma once
#include <hewmesh/volume.h>

namespace hewmesh::io::detail {

// The block mean; rounded to the nearest integer (ties to even) when `round` (integer stored types).
Volume downsample_mean(const Volume& v, bool round);

// The block's most frequent label, ties to the smaller label.
LabelVolume downsample_mode(const LabelVolume& l);

}  // namespace hewmesh::io::detail
