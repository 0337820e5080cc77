#include <hewmesh/segment/edge_lambda.h>
#include <hewmesh/segment/initial_centroids.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace hewmesh::segment {

double estimate_noise_sigma(const CvtInput& in, std::span<const float> centroids) {
  const int64_t nx = in.grid.dims[0], ny = in.grid.dims[1], nz = in.grid.dims[2];
  const int L = static_cast<int>(centroids.size());
  auto nearest = [&](float f) {
    int best = 0;
    for (int k = 1; k < L; ++k)
      if (std::abs(f - centroids[static_cast<std::size_t>(k)]) < std::abs(f - centroids[static_cast<std::size_t>(best)])) best = k;
    return best;
  };
  const int darkest = static_cast<int>(std::min_element(centroids.begin(), centroids.end()) - centroids.begin());
  std::vector<float> r;
  const int64_t step[6] = {1, -1, nx, -nx, nx * ny, -nx * ny};
  for (int64_t z = 1; z + 1 < nz; z += 2)
    for (int64_t y = 1; y + 1 < ny; y += 2)
      for (int64_t x = 1; x + 1 < nx; x += 2) {
        const int64_t i = x + nx * (y + ny * z);
        const auto u = static_cast<std::size_t>(i);
        if (!in.inside[u]) continue;
        const int k = nearest(in.f[u]);
        if (k == darkest) continue;
        double sum = 0;
        bool ok = true;
        for (const int64_t d : step) {
          const auto j = static_cast<std::size_t>(i + d);
          if (!in.inside[j] || nearest(in.f[j]) != k) {
            ok = false;
            break;
          }
          sum += in.f[j];
        }
        if (ok) r.push_back(std::abs(in.f[u] - static_cast<float>(sum / 6.0)));
      }
  if (r.size() < 16) return 0.0;
  auto mid = r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2);
  std::nth_element(r.begin(), mid, r.end());
  return 1.4826 * double(*mid) * std::sqrt(6.0 / 7.0);
}

double resolve_lambda(const SegmentParams& p, const CvtInput& in, SegmentReport& r) {
  const double fixed = validate_segment_params(p);
  if (p.method == SegmentMethod::KMeans || p.lambda) return fixed;
  // The explicit noise rule, else (HEWCVT, the field not forced on) the no-bias rule with the default as
  // its floor.
  const bool no_bias_rule = !(p.lambda_noise_scale > 0) && (!p.bias || p.bias_select) && p.method == SegmentMethod::HEWCVT &&
                            p.lambda_noise_scale_no_bias > 0;
  const double scale = p.lambda_noise_scale > 0 ? p.lambda_noise_scale : no_bias_rule ? p.lambda_noise_scale_no_bias : 0.0;
  if (!(scale > 0)) return fixed;
  r.noise_sigma = estimate_noise_sigma(in, histogram_centroids(in, p.classes));
  if (!(r.noise_sigma > 0)) return fixed;
  const double lambda = scale * r.noise_sigma * r.noise_sigma;
  return no_bias_rule ? std::max(fixed, lambda) : lambda;
}

}  // namespace hewmesh::segment
