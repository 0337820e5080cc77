// A noise-adaptive smoothing of the clustered intensities before the CVT iteration (beyond the paper).
//
// HEWCVT's edge term (eq. 1) smooths the labels, not the data: a voxel at a tissue boundary is still
// classified by its own intensity alone, so on a noisy image the partial-volume voxels, which hold most of
// the errors, are decided by the noise. Averaging a voxel with its neighbours lowers the noise of the data
// term but blurs thin structures, so the filter is only as strong as the image needs: the noise-to-contrast
// ratio ρ = σ̂ / Δ (σ̂ the noise estimate of edge_lambda.h, Δ the smallest gap between the histogram
// centroids of adjacent tissue classes) is brought down to a target ρ₀, and an image with ρ ≤ ρ₀ is not
// changed. A filter weaker than min_weight is not applied either: it removes little noise, and on a strong
// non-uniformity, whose histogram understates the contrast, it only perturbs the bias-field fit.
//
// The filter is the separable 3-tap kernel [w, 1, w] along x, then y, then z (a sampled Gaussian of width
// σ_s = 1/√(−2 ln w) voxels truncated to the 3×3×3 block), normalised over the taps that are used: a
// neighbour is used when it is clustered and not at the image's minimum (f > 0: a brain-extracted scan's
// background); voxels that are not used are not changed. For white noise one pass along one axis keeps
// the fraction v(w) = (1 + 2w²) / (1 + 2w)² of the variance, the three passes v(w)³.
#pragma once
#include <hewmesh/segment/cvt_input.h>

#include <span>

namespace hewmesh::segment {

struct NoiseFilterParams {
  double target = 0.14;      // ρ₀, the noise-to-contrast ratio left after filtering, > 0
  double max_weight = 0.25;  // the strongest tap weight w (σ_s ≈ 0.6 voxel), in (0, 1]
  double min_weight = 0.05;  // a smaller w is not applied (σ_s ≈ 0.41 voxel; 19% of the variance), in [0, max_weight]
};

struct NoiseFilterChoice {
  double noise_to_contrast = 0;  // ρ before filtering (0: not measurable, fewer than two tissue classes)
  double weight = 0;             // the tap weight w chosen, in [0, max_weight]; 0: no filtering
};

// The tap weight that brings ρ = sigma / gap to params.target: the w ∈ [0, max_weight] with
// v(w)³ = (target / ρ)², 0 when ρ ≤ target (or sigma ≤ 0, gap ≤ 0) or when that w is below min_weight,
// max_weight when even it leaves more.
NoiseFilterChoice choose_noise_filter(double sigma, double gap, const NoiseFilterParams& params);

// ρ of `in` (σ̂ with histogram_centroids for `classes` classes; Δ the smallest gap between adjacent
// centroids above the darkest) and the weight for it.
NoiseFilterChoice choose_noise_filter(const CvtInput& in, int classes, const NoiseFilterParams& params);

// Filters in.f in place with tap weight w ∈ [0, 1] (w = 0: unchanged), on `threads` threads (0: all); the
// result does not depend on the thread count.
void filter_intensities(CvtInput& in, double w, int threads);

}  // namespace hewmesh::segment
