#include <hewmesh/error.h>
#include <hewmesh/segment/head_distance.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <string>

namespace hewmesh::segment {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// The lower envelope of the parabolas y = (x − x_q)² + f_q over the finite samples f_q at x_q = q·s,
// evaluated at every sample: d_p = min_q (x_p − x_q)² + f_q (Felzenszwalb–Huttenlocher, algorithm 1).
// f, d: n values; v, z: scratch of n and n + 1 entries.
void envelope_1d(const double* f, double* d, int64_t n, double s, int64_t* v, double* z) {
  int64_t k = -1;
  for (int64_t q = 0; q < n; ++q) {
    if (!std::isfinite(f[q])) continue;
    const double xq = double(q) * s;
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -HUGE_VAL;
      z[1] = HUGE_VAL;
      continue;
    }
    double cut = 0;
    for (;;) {
      const double xv = double(v[k]) * s;
      cut = ((f[q] + xq * xq) - (f[v[k]] + xv * xv)) / (2 * (xq - xv));
      if (k > 0 && cut <= z[k]) --k;
      else break;
    }
    ++k;
    v[k] = q;
    z[k] = cut;
    z[k + 1] = HUGE_VAL;
  }
  if (k < 0) {
    for (int64_t p = 0; p < n; ++p) d[p] = HUGE_VAL;
    return;
  }
  int64_t j = 0;
  for (int64_t p = 0; p < n; ++p) {
    const double xp = double(p) * s;
    while (z[j + 1] < xp) ++j;
    const double dx = xp - double(v[j]) * s;
    d[p] = dx * dx + f[v[j]];
  }
}

// One separable pass along `axis`: every line of the volume through the 1D envelope, in place.
void pass(const Grid& g, std::vector<float>& vol, int axis) {
  const int64_t nx = g.dims[0], ny = g.dims[1];
  const int64_t n = g.dims[static_cast<std::size_t>(axis)];
  const int64_t stride = axis == 0 ? 1 : axis == 1 ? nx : nx * ny;
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  const int64_t na = g.dims[static_cast<std::size_t>(a)], nb = g.dims[static_cast<std::size_t>(b)];
  const int64_t sa = a == 0 ? 1 : a == 1 ? nx : nx * ny, sb = b == 0 ? 1 : b == 1 ? nx : nx * ny;
  const double s = g.spacing[static_cast<std::size_t>(axis)];
  tbb::parallel_for(tbb::blocked_range<int64_t>(0, na * nb, 64), [&](const tbb::blocked_range<int64_t>& r) {
    std::vector<double> f(static_cast<std::size_t>(n)), d(static_cast<std::size_t>(n)), z(static_cast<std::size_t>(n) + 1);
    std::vector<int64_t> v(static_cast<std::size_t>(n));
    for (int64_t line = r.begin(); line != r.end(); ++line) {
      const int64_t base = (line % na) * sa + (line / na) * sb;
      for (int64_t q = 0; q < n; ++q) f[static_cast<std::size_t>(q)] = vol[static_cast<std::size_t>(base + q * stride)];
      envelope_1d(f.data(), d.data(), n, s, v.data(), z.data());
      for (int64_t q = 0; q < n; ++q)
        vol[static_cast<std::size_t>(base + q * stride)] = static_cast<float>(d[static_cast<std::size_t>(q)]);
    }
  });
}

void check_size(const Grid& g, std::size_t size, const char* what) {
  if (static_cast<int64_t>(size) != g.voxel_count())
    fail(ErrorKind::InvalidInput, std::string(what) + ": " + std::to_string(size) + " voxels, the grid has " +
                                      std::to_string(g.voxel_count()));
}

Mask within(const std::vector<float>& d2, double radius_mm, bool inside) {
  const float r2 = static_cast<float>(radius_mm * radius_mm * (1 + 1e-6) + 1e-9);
  Mask out(d2.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, d2.size(), 1 << 16), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) out[i] = (d2[i] <= r2) == inside;
  });
  return out;
}

}  // namespace

std::vector<float> squared_distance_to(const Grid& grid, std::span<const uint8_t> target) {
  check_size(grid, target.size(), "squared_distance_to: target");
  std::vector<float> d2(target.size());
  for (std::size_t i = 0; i < target.size(); ++i) d2[i] = target[i] ? 0.0f : kInf;
  for (int axis = 0; axis < 3; ++axis)
    if (grid.dims[static_cast<std::size_t>(axis)] > 0) pass(grid, d2, axis);
  return d2;
}

Mask dilate(const Grid& grid, std::span<const uint8_t> mask, double radius_mm) {
  if (radius_mm <= 0) return Mask(mask.begin(), mask.end());
  return within(squared_distance_to(grid, mask), radius_mm, true);
}

Mask erode(const Grid& grid, std::span<const uint8_t> mask, double radius_mm) {
  check_size(grid, mask.size(), "erode: mask");
  if (radius_mm <= 0) return Mask(mask.begin(), mask.end());
  Mask outside(mask.size());
  for (std::size_t i = 0; i < mask.size(); ++i) outside[i] = !mask[i];
  return within(squared_distance_to(grid, outside), radius_mm, false);
}

Mask close(const Grid& grid, std::span<const uint8_t> mask, double radius_mm) {
  return erode(grid, dilate(grid, mask, radius_mm), radius_mm);
}

Mask open(const Grid& grid, std::span<const uint8_t> mask, double radius_mm) {
  return dilate(grid, erode(grid, mask, radius_mm), radius_mm);
}

}  // namespace hewmesh::segment
