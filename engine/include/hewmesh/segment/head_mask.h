// head_mask: the voxels of a head (or of whatever object an image shows on a dark background: air in an
// MRI, air at about −1000 HU in a CT). The image is smoothed by a Gaussian (which divides the noise by
// about 10 at σ = 1 voxel and keeps a step edge where it was), thresholded at the valley of its
// histogram between the background's peak and the tissue's main peak (the minimum-error split between
// two modes); its holes are filled in 3D (the brain inside the scalp, parted from it by dark skull and
// CSF in a T1, joins it), the largest face-connected component is kept and its holes are filled slice by
// slice along every axis, so that cavities inside the head (dark skull and air in a T1) belong to it
// even where the head is cut by the image's border at the neck.
#pragma once
#include <hewmesh/segment/head_distance.h>
#include <hewmesh/volume.h>

#include <cstdint>
#include <optional>

namespace hewmesh::segment {

struct HeadMaskParams {
  double smoothing_mm = 1.0;        // Gaussian σ in mm, ≥ 0 (0: none)
  int histogram_bins = 256;         // over [min, 99.9th percentile] of the smoothed image, ≥ 16
  std::optional<double> threshold;  // image units: use this instead of the valley
};

struct HeadMaskResult {
  Mask mask;                  // grid.voxel_count() flags
  double threshold = 0;       // image units: smoothed intensity above it is head
  double background = 0;      // the background peak's intensity (image units)
  double tissue_peak = 0;     // the tissue peak's intensity (image units)
  int64_t voxels = 0;         // voxels in the mask
  int64_t filled_voxels = 0;  // of them, added by hole filling
};

// image: finite values on any grid. Throws Error(InvalidInput) for an empty or constant image or
// params out of range.
HeadMaskResult head_mask(const Volume& image, const HeadMaskParams& params = {});

// The image smoothed by a separable Gaussian of σ = sigma_mm (≥ 0) on each axis in mm (kernel cut at
// 3σ, renormalised at the grid's border).
Volume smooth_gaussian(const Volume& image, double sigma_mm);

}  // namespace hewmesh::segment
