#include <hewmesh/segment/edge_lambda.h>
#include <hewmesh/segment/initial_centroids.h>
#include <hewmesh/segment/noise_filter.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "../core/parallel.h"

namespace hewmesh::segment {

namespace {

// The fraction of white-noise variance the three passes keep.
double kept_variance(double w) {
  const double v = (1 + 2 * w * w) / ((1 + 2 * w) * (1 + 2 * w));
  return v * v * v;
}

// One pass of [w, 1, w] along the axis of stride `step` (extent `len` along it): out from src, over the
// used voxels (used[i]), each normalised by the taps it uses.
void filter_axis(const CvtInput& in, const std::vector<uint8_t>& used, const std::vector<float>& src,
                 std::vector<float>& out, int axis, float w, int threads) {
  const auto& d = in.grid.dims;
  const int64_t nx = d[0], ny = d[1], nz = d[2];
  const int64_t step = axis == 0 ? 1 : axis == 1 ? nx : nx * ny;
  const int64_t len = d[static_cast<std::size_t>(axis)];
  core::detail::parallel_ranges(nz, threads, [&](int64_t z0, int64_t z1, int) {
    for (int64_t z = z0; z < z1; ++z)
      for (int64_t y = 0; y < ny; ++y)
        for (int64_t x = 0; x < nx; ++x) {
          const int64_t i = x + nx * (y + ny * z);
          const auto u = static_cast<std::size_t>(i);
          if (!used[u]) {
            out[u] = src[u];
            continue;
          }
          const int64_t pos = axis == 0 ? x : axis == 1 ? y : z;
          float sum = src[u], weight = 1.0f;
          if (pos > 0 && used[u - static_cast<std::size_t>(step)]) {
            sum += w * src[u - static_cast<std::size_t>(step)];
            weight += w;
          }
          if (pos + 1 < len && used[u + static_cast<std::size_t>(step)]) {
            sum += w * src[u + static_cast<std::size_t>(step)];
            weight += w;
          }
          out[u] = sum / weight;
        }
  });
}

}  // namespace

NoiseFilterChoice choose_noise_filter(double sigma, double gap, const NoiseFilterParams& params) {
  NoiseFilterChoice c;
  if (!(sigma > 0) || !(gap > 0)) return c;
  c.noise_to_contrast = sigma / gap;
  if (c.noise_to_contrast <= params.target) return c;
  const double keep = (params.target / c.noise_to_contrast) * (params.target / c.noise_to_contrast);
  if (kept_variance(params.max_weight) >= keep) {
    c.weight = params.max_weight;
    return c;
  }
  double lo = 0, hi = params.max_weight;  // kept_variance falls from 1 at w = 0
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (kept_variance(mid) > keep ? lo : hi) = mid;
  }
  c.weight = 0.5 * (lo + hi);
  if (c.weight < params.min_weight) c.weight = 0;
  return c;
}

NoiseFilterChoice choose_noise_filter(const CvtInput& in, int classes, const NoiseFilterParams& params) {
  std::vector<float> c = histogram_centroids(in, classes);
  const double sigma = estimate_noise_sigma(in, c);
  std::sort(c.begin(), c.end());
  double gap = 0;
  for (std::size_t k = 2; k < c.size(); ++k) {
    const double g = double(c[k]) - double(c[k - 1]);
    if (g > 0 && (gap == 0 || g < gap)) gap = g;
  }
  return choose_noise_filter(sigma, gap, params);
}

void filter_intensities(CvtInput& in, double w, int threads) {
  if (!(w > 0)) return;
  const int t = core::detail::resolve_threads(threads);
  std::vector<uint8_t> used(in.f.size());
  for (std::size_t i = 0; i < used.size(); ++i) used[i] = in.inside[i] && in.f[i] > 0.0f;
  std::vector<float> tmp(in.f.size());
  const auto wf = static_cast<float>(w);
  filter_axis(in, used, in.f, tmp, 0, wf, t);
  filter_axis(in, used, tmp, in.f, 1, wf, t);
  filter_axis(in, used, in.f, tmp, 2, wf, t);
  in.f.swap(tmp);
}

}  // namespace hewmesh::segment
