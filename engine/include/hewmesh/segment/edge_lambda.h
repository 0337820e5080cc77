// The weight λ of the edge term (eq. 1, cvt_assign.h) for a given image: the fixed default, or a multiple
// of the image's noise variance. The edge term then keeps its weight relative to (f − c)², which scales
// with σ², as the Potts prior does in a Gaussian Markov random field (λ plays the part of σ²·β).
#pragma once
#include <hewmesh/segment/cvt_input.h>
#include <hewmesh/segment/segment.h>

#include <span>

namespace hewmesh::segment {

// Robust noise level σ̂ of the [0, 1] intensities: 1.4826 · median |f_i − mean of its 6 face neighbours| ·
// √(6/7), over voxels (every second one along each axis, not on the grid's border) whose 6 neighbours are
// clustered and have the same nearest centroid as i, that centroid not the darkest (background and air
// carry no tissue noise). White noise of σ gives σ̂ ≈ σ; a smooth bias field or edges barely move the
// median. centroids: L ≥ 1 values in [0, 1]. Returns 0 when fewer than 16 voxels qualify.
double estimate_noise_sigma(const CvtInput& in, std::span<const float> centroids);

// λ for these params and data, ≥ 0 (p valid: throws what validate_segment_params throws):
//  * p.lambda set: p.lambda; k-means without it: default_lambda(k-means) = 0;
//  * p.lambda_noise_scale > 0: lambda_noise_scale · σ̂²;
//  * HEWCVT with the bias field not forced on (off, or selected by the data: p.bias_select) and
//    p.lambda_noise_scale_no_bias > 0: max(default_lambda(HEWCVT), lambda_noise_scale_no_bias · σ̂²);
//  * otherwise, or when σ̂ = 0: default_lambda(p.method).
// σ̂ is estimate_noise_sigma with histogram_centroids (whatever p.init is, so that λ does not depend on the
// seed); it is written to r.noise_sigma when estimated (r is not otherwise changed).
double resolve_lambda(const SegmentParams& p, const CvtInput& in, SegmentReport& r);

}  // namespace hewmesh::segment
