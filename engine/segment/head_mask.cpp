#include <hewmesh/error.h>
#include <hewmesh/segment/head_components.h>
#include <hewmesh/segment/head_mask.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace hewmesh::segment {

namespace {

// One separable pass of the Gaussian along `axis`, from `in` to `out`.
void smooth_axis(const Grid& g, const std::vector<float>& in, std::vector<float>& out, int axis, double sigma_vox) {
  const int radius = static_cast<int>(std::ceil(3 * sigma_vox));
  std::vector<double> w(static_cast<std::size_t>(2 * radius + 1));
  for (int k = -radius; k <= radius; ++k) w[static_cast<std::size_t>(k + radius)] = std::exp(-0.5 * k * k / (sigma_vox * sigma_vox));
  const int64_t nx = g.dims[0], ny = g.dims[1], n = g.dims[static_cast<std::size_t>(axis)];
  const int64_t stride = axis == 0 ? 1 : axis == 1 ? nx : nx * ny;
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  const int64_t na = g.dims[static_cast<std::size_t>(a)], nb = g.dims[static_cast<std::size_t>(b)];
  const int64_t sa = a == 0 ? 1 : a == 1 ? nx : nx * ny, sb = b == 0 ? 1 : b == 1 ? nx : nx * ny;
  tbb::parallel_for(tbb::blocked_range<int64_t>(0, na * nb, 64), [&](const tbb::blocked_range<int64_t>& r) {
    for (int64_t line = r.begin(); line != r.end(); ++line) {
      const int64_t base = (line % na) * sa + (line / na) * sb;
      for (int64_t q = 0; q < n; ++q) {
        double s = 0, ws = 0;
        for (int64_t k = std::max<int64_t>(-radius, -q); k <= std::min<int64_t>(radius, n - 1 - q); ++k) {
          const double wk = w[static_cast<std::size_t>(k + radius)];
          s += wk * in[static_cast<std::size_t>(base + (q + k) * stride)];
          ws += wk;
        }
        out[static_cast<std::size_t>(base + q * stride)] = static_cast<float>(s / ws);
      }
    }
  });
}

struct Valley {
  double threshold = 0, background = 0, tissue = 0;
};

// The histogram valley between the background's peak (the largest bin in the lower third) and the
// tissue's peak (the largest bin at least 1/16 of the range above it), on a 5-bin box-smoothed histogram
// of [min, 99.9th percentile].
Valley histogram_valley(const std::vector<float>& v, int bins) {
  const auto [mn, mx] = std::minmax_element(v.begin(), v.end());
  const double lo = *mn, top = *mx;
  if (!(top > lo)) fail(ErrorKind::InvalidInput, "head mask: the image is constant");
  constexpr int kFine = 8192;
  std::vector<int64_t> fine(kFine, 0);
  for (float x : v) ++fine[static_cast<std::size_t>(std::min<double>(kFine - 1, (x - lo) / (top - lo) * kFine))];
  int64_t acc = 0, cut = static_cast<int64_t>(0.999 * static_cast<double>(v.size()));
  int p = 0;
  while (p < kFine - 1 && acc + fine[static_cast<std::size_t>(p)] < cut) acc += fine[static_cast<std::size_t>(p++)];
  const double hi = std::max(lo + (p + 1) * (top - lo) / kFine, lo + 1e-6 * (top - lo));
  std::vector<double> h(static_cast<std::size_t>(bins), 0), hs(h.size(), 0);
  for (float x : v)
    if (x <= hi) ++h[static_cast<std::size_t>(std::min<double>(bins - 1, (x - lo) / (hi - lo) * bins))];
  for (int i = 0; i < bins; ++i)
    for (int k = std::max(0, i - 2); k <= std::min(bins - 1, i + 2); ++k) hs[static_cast<std::size_t>(i)] += h[static_cast<std::size_t>(k)] / 5;
  const auto at = [&](int i) { return hs[static_cast<std::size_t>(i)]; };
  int bg = 0;
  for (int i = 1; i < bins / 3; ++i)
    if (at(i) > at(bg)) bg = i;
  int tissue = std::min(bins - 1, bg + std::max(2, bins / 16));
  for (int i = tissue; i < bins; ++i)
    if (at(i) > at(tissue)) tissue = i;
  int valley = bg + 1;
  for (int i = bg + 1; i < tissue; ++i)
    if (at(i) < at(valley)) valley = i;
  const double w = (hi - lo) / bins;
  return {lo + valley * w, lo + (bg + 0.5) * w, lo + (tissue + 0.5) * w};
}

}  // namespace

Volume smooth_gaussian(const Volume& image, double sigma_mm) {
  if (!(sigma_mm >= 0)) fail(ErrorKind::InvalidInput, "smooth_gaussian: sigma must be >= 0 mm, got " + std::to_string(sigma_mm));
  Volume out = image;
  std::vector<float> tmp(out.data.size());
  for (int axis = 0; axis < 3; ++axis) {
    const double s = sigma_mm / image.grid.spacing[static_cast<std::size_t>(axis)];
    if (s < 0.1 || image.grid.dims[static_cast<std::size_t>(axis)] < 2) continue;
    smooth_axis(image.grid, out.data, tmp, axis, s);
    out.data.swap(tmp);
  }
  return out;
}

HeadMaskResult head_mask(const Volume& image, const HeadMaskParams& params) {
  const Grid& g = image.grid;
  if (g.voxel_count() <= 0 || static_cast<int64_t>(image.data.size()) != g.voxel_count())
    fail(ErrorKind::InvalidInput, "head mask: empty image or data size differs from its grid");
  if (params.histogram_bins < 16)
    fail(ErrorKind::InvalidInput, "head mask: histogram_bins must be >= 16, got " + std::to_string(params.histogram_bins));
  const Volume smooth = smooth_gaussian(image, params.smoothing_mm);
  HeadMaskResult r;
  const Valley v = histogram_valley(smooth.data, params.histogram_bins);
  r.threshold = params.threshold ? *params.threshold : v.threshold;
  r.background = v.background;
  r.tissue_peak = v.tissue;
  Mask above(smooth.data.size());
  for (std::size_t i = 0; i < above.size(); ++i) above[i] = smooth.data[i] > r.threshold;
  // Holes first: a scalp shell and the brain inside it, parted by dark skull and CSF, are one body.
  const Mask largest = largest_component(g, fill_holes(g, above));
  r.mask = fill_holes_in_slices(g, largest);
  for (std::size_t i = 0; i < r.mask.size(); ++i) {
    r.voxels += r.mask[i] != 0;
    r.filled_voxels += r.mask[i] && !above[i];
  }
  return r;
}

}  // namespace hewmesh::segment
