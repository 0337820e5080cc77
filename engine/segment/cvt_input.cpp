#include <hewmesh/error.h>
#include <hewmesh/segment/cvt_input.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace hewmesh::segment {

double validate_segment_params(const SegmentParams& p) {
  auto bad = [](const std::string& m) { fail(ErrorKind::InvalidInput, m); };
  if (p.classes < 2 || p.classes > 255)
    bad("--classes must be in [2, 255], got " + std::to_string(p.classes));
  if (p.omega < 1 || p.omega > 10) bad("--omega must be in [1, 10], got " + std::to_string(p.omega));
  if (p.max_iterations < 1) bad("--max-iter must be at least 1, got " + std::to_string(p.max_iterations));
  if (!(p.tolerance >= 0)) bad("the energy tolerance must be >= 0");
  if (p.bias_degree < 1 || p.bias_degree > 7) bad("the bias-field degree must be in [1, 7]");
  if (p.bias_max_degree < 1 || p.bias_max_degree > 7) bad("the highest candidate bias-field degree must be in [1, 7]");
  if (!(p.pv_max_shift >= 0 && p.pv_max_shift <= 0.5)) bad("the largest volume threshold shift must be in [0, 0.5]");
  if (!std::isfinite(p.noise_filter_target) || p.noise_filter_target < 0) bad("the noise filter target must be >= 0");
  if (p.bias_trial_refits < 0) bad("the trial bias-field refits must be >= 0");
  if (p.bias_strong_degree < 0 || p.bias_strong_degree > 7) bad("the strong bias-field degree must be in [0, 7]");
  if (!(p.bias_strong_log_sd >= 0)) bad("the strong-field threshold must be >= 0");
  if (p.min_segment_voxels < 0) bad("the minimum segment size must be >= 0");
  if (p.bias_iterations < 0) bad("the bias-field iterations must be >= 0");
  if (p.random_candidates < 1 || p.random_candidates > 1000)
    bad("the random-start candidates must be in [1, 1000], got " + std::to_string(p.random_candidates));
  const double lambda = p.lambda ? *p.lambda : default_lambda(p.method);
  if (!std::isfinite(lambda) || lambda < 0) bad("--lambda must be a finite number >= 0, got " + std::to_string(lambda));
  if (!std::isfinite(p.lambda_noise_scale) || p.lambda_noise_scale < 0) bad("the lambda noise scale must be >= 0");
  if (!std::isfinite(p.lambda_noise_scale_no_bias) || p.lambda_noise_scale_no_bias < 0)
    bad("the bias-off lambda noise scale must be >= 0");
  return lambda;
}

CvtInput prepare_cvt_input(const Volume& image, const LabelVolume* mask) {
  const int64_t n = image.grid.voxel_count();
  if (n <= 0 || static_cast<int64_t>(image.data.size()) != n)
    fail(ErrorKind::InvalidInput, "the image is empty or its data does not match its dimensions");
  CvtInput in;
  in.grid = image.grid;
  in.masked = mask != nullptr;
  if (mask) {
    if (mask->grid.dims != image.grid.dims)
      fail(ErrorKind::InvalidInput, "the mask's dimensions differ from the image's");
    std::vector<uint8_t> flags(static_cast<std::size_t>(n));
    for (int64_t i = 0; i < n; ++i) flags[static_cast<std::size_t>(i)] = mask->data[static_cast<std::size_t>(i)] != 0;
    in.inside = ClusterMask(std::move(flags));
  }
  float lo = __builtin_huge_valf(), hi = -__builtin_huge_valf();
  int64_t nonfinite = 0, first_bad = -1;
  for (int64_t i = 0; i < n; ++i) {
    const float v = image.data[static_cast<std::size_t>(i)];
    if (!std::isfinite(v)) {
      if (first_bad < 0) first_bad = i;
      ++nonfinite;
      continue;
    }
    if (!in.inside[static_cast<std::size_t>(i)]) continue;
    ++in.clustered;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (nonfinite)
    fail(ErrorKind::InvalidInput, "the image has " + std::to_string(nonfinite) + " NaN/Inf voxels (first at index " +
                                      std::to_string(first_bad) + "); expected finite intensities");
  if (in.clustered == 0) fail(ErrorKind::InvalidInput, "the mask is empty: no voxel to segment");
  if (!(hi > lo))
    fail(ErrorKind::InvalidInput, "the image is constant (" + std::to_string(lo) +
                                      (mask ? " inside the mask" : "") + "): nothing to segment");
  in.lo = lo;
  in.hi = hi;
  in.f = Intensities(static_cast<std::size_t>(n), 1.0);
  const double scale = 1.0 / (double(hi) - double(lo));
  for (int64_t i = 0; i < n; ++i)
    if (in.inside[static_cast<std::size_t>(i)])
      in.f.set(static_cast<std::size_t>(i), (double(image.data[static_cast<std::size_t>(i)]) - lo) * scale);
  return in;
}

}  // namespace hewmesh::segment
