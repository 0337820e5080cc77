// A segmentation with its global quantities frozen, so that any block of a volume can be segmented on its
// own: the basis of segmenting volumes larger than memory (pipeline/streamed_segmentation.h).
//
// A finished segmentation (segment_volume) leaves its generators, its bias field, its intensity scaling,
// its noise filter, λ and the volume-unbiased offsets β; frozen_from_run collects them. The frozen
// segmentation of an image is then, with nothing fitted or estimated:
//   1. f = clamp((v − lo) / (hi − lo), 0, 1), coded as CvtInput::f (16 bits);
//   2. the noise filter with the frozen tap weight (noise_filter.h);
//   3. g = f / b(x) with the frozen field (g = f where f = 0), coded over [0, g_max];
//   4. U_0 = every voxel to its nearest generator by intensity alone (dist² plus the offsets);
//   5. `sweeps` Jacobi sweeps of eq. (1) with the frozen generators and offsets (cvt_assign_marked with the
//      ω-ring counts of the previous sweep).
// Labels are the generators' ranks (0 = darkest), as segment_volume numbers them without a mask. Every
// voxel is clustered (no mask). What a voxel gets depends only on the voxels within frozen_halo of it:
// the filter reads one voxel along each axis and each sweep ω more. So a block read with that many voxels
// of halo on every side that is not the volume's border gives, on its interior, exactly the labels of the
// whole volume segmented at once (the property tests/engine/segment/test_frozen_segmentation.cpp checks).
// The speck merge (merge_segments.h, merge_segments_blocks.h) follows on the whole label volume.
//
// The bias field is a polynomial of the *global* voxel coordinates: axis a's Legendre argument is
// t = 2 x_a / extent[a] − 1 with x_a the voxel's index in the whole volume, so a field fitted on a coarse
// sample of the volume (every s-th voxel, extent s·(n_coarse − 1)) is evaluated at full resolution
// without being refitted (a voxel past the sample's extent extrapolates by less than s voxels).
#pragma once
#include <hewmesh/segment/bias_field.h>
#include <hewmesh/segment/segment.h>
#include <hewmesh/volume.h>

#include <array>
#include <cstdint>
#include <vector>

namespace hewmesh::segment {

struct FrozenSegmentation {
  SegmentMethod method = SegmentMethod::HEWCVT;
  int omega = 1;                  // ring radius, [1, 10]
  double lo = 0, hi = 1;          // intensity scaling, hi > lo (image units)
  double filter_weight = 0;       // the noise filter's tap weight, [0, 1] (0: no filter)
  double lambda = 0;              // λ ≥ 0, [0, 1]² units
  std::vector<float> centroids;   // L ≥ 2 generators in [0, 1] units, ascending
  std::vector<float> offsets;     // empty, or L per-class terms β (volume_assignment.h), in centroid order
  BiasField field;                // unfitted: b ≡ 1
  std::array<double, 3> extent{1, 1, 1};  // the field's frame (see above), voxels, > 0
  double g_max = 1;               // g's code range (> 0); a larger g is stored at g_max
  int sweeps = 8;                 // Jacobi sweeps after U_0, [0, 100]
  int classes() const { return static_cast<int>(centroids.size()); }
};

// The frozen quantities of a finished run on `sample` (the image segment_volume was given), taken as every
// `stride`-th voxel of a larger volume starting at voxel 0 (stride 1: the volume itself). result: the
// run's result (report.centroids, intensity_lo/hi, lambda, noise_filter_weight, and its `frozen` part).
// Throws Error(InvalidInput) for a masked run, more than kMarkedClasses classes or stride < 1.
FrozenSegmentation frozen_from_run(const SegmentResult& result, const Grid& sample, int stride, int sweeps);

// Checks fz's fields against the ranges above; throws Error(InvalidInput) naming the field.
void validate_frozen(const FrozenSegmentation& fz);

// Voxels of halo a block needs on every inner side for its interior to be exact: 1 + sweeps · ω (the filter
// only when it is on).
int frozen_halo(const FrozenSegmentation& fz);

struct FrozenBlockReport {
  std::vector<int64_t> changed;  // per sweep, voxels whose label changed in the block's `count_box`
};

// The frozen segmentation of `image`, a block of the whole volume whose voxel (0, 0, 0) is the volume's
// voxel `origin`: one label per voxel of the block (x fastest), 0 .. L − 1. Exact at the voxels at least
// frozen_halo(fz) away from every face of the block that is not on the volume's border. count_box: the
// block-local box [begin, end) whose changes are counted (null: none). threads: 0 = all. Throws
// Error(InvalidInput) as validate_frozen, for NaN/Inf voxels or an empty image.
std::vector<uint8_t> segment_block_frozen(const Volume& image, const std::array<int64_t, 3>& origin,
                                          const FrozenSegmentation& fz, int threads,
                                          const std::array<std::array<int64_t, 3>, 2>* count_box = nullptr,
                                          FrozenBlockReport* report = nullptr);

// The whole volume at once, then the speck merge (merge_small_segments, every voxel clustered, min_voxels
// ≤ 1: none): the reference a streamed run must equal.
LabelVolume segment_frozen(const Volume& image, const FrozenSegmentation& fz, int64_t min_voxels, int threads);

}  // namespace hewmesh::segment
