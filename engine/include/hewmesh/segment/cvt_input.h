// The input of the CVT segmentation (segment.h): the parameters checked once, and the clustered
// intensities scaled to [0, 1].
//
// prepare_cvt_input scales each clustered voxel's intensity v_i to f_i = (v_i − lo) / (hi − lo), computed
// in double and stored as a 16-bit code (intensities.h), with lo and hi the minimum and maximum over the
// clustered voxels; voxels outside the mask get f_i = 0. Every later step works on f and reports centroids back in the
// image's units as lo + c · (hi − lo).
#pragma once
#include <hewmesh/segment/cluster_mask.h>
#include <hewmesh/segment/intensities.h>
#include <hewmesh/segment/segment.h>
#include <hewmesh/volume.h>

#include <cstdint>
#include <vector>

namespace hewmesh::segment {

struct CvtInput {
  Grid grid;                    // the image's grid; n = grid.voxel_count()
  Intensities f;                // n intensities in [0, 1] on clustered voxels, 0 elsewhere
  ClusterMask inside;           // the clustered voxels (every voxel without a mask: no flags stored)
  int64_t clustered = 0;        // voxels with inside = 1, ≥ 1
  double lo = 0, hi = 1;        // image value = lo + f · (hi − lo); hi > lo
  bool masked = false;          // a mask was given (the output labels clusters 1..L, 0 outside)
};

// Checks every field of `p` against the ranges documented in SegmentParams: classes in [2, 255], ω in
// [1, 10], max_iterations ≥ 1, tolerance ≥ 0, bias degrees, the strong-field threshold, the minimum segment
// size, the bias iterations, random_candidates in [1, 1000], λ (given, or default_lambda(method)) finite and
// ≥ 0, both noise scales finite and ≥ 0. Returns that λ (before any noise rule, see resolve_lambda).
// Throws Error(InvalidInput) with a one-line message naming the option, its range and the value given.
double validate_segment_params(const SegmentParams& p);

// image: nx × ny × nz finite floats (any units). mask: optional, the same dimensions, non-zero = clustered.
// Throws Error(InvalidInput) when the image is empty or its data size differs from its voxel count, the
// mask's dimensions differ, any voxel is NaN or Inf (the message gives their count and the first index),
// the mask is empty, or the clustered intensities are constant.
CvtInput prepare_cvt_input(const Volume& image, const LabelVolume* mask);

}  // namespace hewmesh::segment
