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

// One tap sum of [w, 1, w]: v at the centre, a and b the neighbours (used when ua, ub), normalised by the
// taps used.
inline float tap3(float v, bool ua, float a, bool ub, float b, float w) {
  float sum = v, weight = 1.0f;
  if (ua) {
    sum += w * a;
    weight += w;
  }
  if (ub) {
    sum += w * b;
    weight += w;
  }
  return sum / weight;
}

// Plane z after the passes along x and then y (nx · ny floats into `out`; `row`: scratch of the same
// size). A voxel that is not used keeps its value.
template <class Used>
void filter_plane_xy(const CvtInput& in, const Used& used, int64_t z, float w, std::vector<float>& row,
                     std::vector<float>& out) {
  const int64_t nx = in.grid.dims[0], ny = in.grid.dims[1];
  const int64_t base = nx * ny * z;
  for (int64_t y = 0; y < ny; ++y)
    for (int64_t x = 0; x < nx; ++x) {
      const int64_t i = base + x + nx * y;
      const auto p = static_cast<std::size_t>(x + nx * y);
      row[p] = !used(i) ? in.f[std::size_t(i)]
                        : tap3(in.f[std::size_t(i)], x > 0 && used(i - 1), x > 0 ? in.f[std::size_t(i - 1)] : 0.0f,
                               x + 1 < nx && used(i + 1), x + 1 < nx ? in.f[std::size_t(i + 1)] : 0.0f, w);
    }
  for (int64_t y = 0; y < ny; ++y)
    for (int64_t x = 0; x < nx; ++x) {
      const int64_t i = base + x + nx * y;
      const auto p = static_cast<std::size_t>(x + nx * y);
      out[p] = !used(i) ? row[p]
                        : tap3(row[p], y > 0 && used(i - nx), y > 0 ? row[p - std::size_t(nx)] : 0.0f,
                               y + 1 < ny && used(i + nx), y + 1 < ny ? row[p + std::size_t(nx)] : 0.0f, w);
    }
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
  const int64_t nx = in.grid.dims[0], ny = in.grid.dims[1], nz = in.grid.dims[2], plane = nx * ny;
  const std::span<const uint16_t> code = in.f.codes();
  const auto used = [&](int64_t i) { return in.inside[std::size_t(i)] && code[std::size_t(i)] > 0; };
  const auto wf = static_cast<float>(w);
  // The passes along x and y are within a plane; the pass along z reads the planes z − 1, z, z + 1 after
  // them. So each part filters its planes with a window of three xy-filtered planes, reading the old
  // codes and writing a new store (the old one is read by the neighbouring parts).
  Intensities out(in.f.size(), 65535.0 * double(in.f.step()));
  core::detail::parallel_ranges(nz, t, [&](int64_t z0, int64_t z1, int) {
    const auto np = static_cast<std::size_t>(plane);
    std::vector<float> row(np), below(np), mid(np), above(np);
    if (z0 > 0) filter_plane_xy(in, used, z0 - 1, wf, row, below);
    filter_plane_xy(in, used, z0, wf, row, mid);
    for (int64_t z = z0; z < z1; ++z) {
      if (z + 1 < nz) filter_plane_xy(in, used, z + 1, wf, row, above);
      for (int64_t p = 0; p < plane; ++p) {
        const int64_t i = p + plane * z;
        const auto q = static_cast<std::size_t>(p);
        out.set(std::size_t(i), !used(i) ? mid[q]
                                         : tap3(mid[q], z > 0 && used(i - plane), below[q], z + 1 < nz && used(i + plane),
                                                above[q], wf));
      }
      below.swap(mid);
      mid.swap(above);
    }
  });
  in.f = std::move(out);
}

}  // namespace hewmesh::segment
