#include <hewmesh/io/volume_summary.h>

#include <algorithm>
#include <cmath>

namespace hewmesh::io {

namespace {
constexpr double kPercent[5] = {1, 25, 50, 75, 99};

// Value at which the cumulative count first reaches q of n, over `counts` bins whose k-th value is value(k).
template <class F>
double quantile(const std::vector<int64_t>& counts, int64_t n, double q, F value) {
  const double target = q / 100.0 * static_cast<double>(n);
  int64_t cum = 0;
  for (std::size_t k = 0; k < counts.size(); ++k) {
    cum += counts[k];
    if (static_cast<double>(cum) >= target && cum > 0) return value(k);
  }
  return value(counts.size() - 1);
}
}  // namespace

VolumeSummary summarize(const Volume& v, const VolumeSummaryParams& p) {
  VolumeSummary s;
  s.voxels = v.grid.voxel_count();
  double mn = INFINITY, mx = -INFINITY, sum = 0, sum2 = 0;
  bool integer = true;
  for (float x : v.data) {
    if (!std::isfinite(x)) continue;
    ++s.finite;
    s.nonzero += x != 0;
    mn = std::min<double>(mn, x);
    mx = std::max<double>(mx, x);
    sum += x;
    sum2 += static_cast<double>(x) * x;
    integer = integer && x == std::floor(x);
  }
  if (s.finite == 0) return s;
  s.min = mn;
  s.max = mx;
  s.mean = sum / static_cast<double>(s.finite);
  s.stddev = std::sqrt(std::max(0.0, sum2 / static_cast<double>(s.finite) - s.mean * s.mean));
  s.integer_valued = integer;

  const int bins = std::max(1, p.histogram_bins);
  s.histogram.assign(static_cast<std::size_t>(bins), 0);
  const double width = mx > mn ? (mx - mn) / bins : 1.0;
  auto coarse_bin = [&](double x) { return std::min<int64_t>(bins - 1, static_cast<int64_t>((x - mn) / width)); };

  if (integer && mx - mn <= double(1 << 20)) {
    std::vector<int64_t> counts(static_cast<std::size_t>(mx - mn) + 1, 0);
    for (float x : v.data)
      if (std::isfinite(x)) ++counts[static_cast<std::size_t>(x - mn)];
    s.distinct = 0;
    for (std::size_t k = 0; k < counts.size(); ++k) {
      if (!counts[k]) continue;
      ++s.distinct;
      s.histogram[static_cast<std::size_t>(coarse_bin(mn + static_cast<double>(k)))] += counts[k];
    }
    if (s.distinct <= p.max_labels)
      for (std::size_t k = 0; k < counts.size(); ++k)
        if (counts[k]) s.labels.emplace_back(static_cast<int64_t>(mn) + static_cast<int64_t>(k), counts[k]);
    for (int i = 0; i < 5; ++i)
      s.percentiles[static_cast<std::size_t>(i)] =
          quantile(counts, s.finite, kPercent[i], [&](std::size_t k) { return mn + static_cast<double>(k); });
    s.percentiles_exact = true;
    return s;
  }
  constexpr int kFine = 4096;
  std::vector<int64_t> fine(kFine, 0);
  const double fw = mx > mn ? (mx - mn) / kFine : 1.0;
  for (float x : v.data) {
    if (!std::isfinite(x)) continue;
    ++fine[static_cast<std::size_t>(std::min<int64_t>(kFine - 1, static_cast<int64_t>((x - mn) / fw)))];
    ++s.histogram[static_cast<std::size_t>(coarse_bin(x))];
  }
  for (int i = 0; i < 5; ++i)
    s.percentiles[static_cast<std::size_t>(i)] =
        quantile(fine, s.finite, kPercent[i], [&](std::size_t k) { return mn + static_cast<double>(k) * fw; });
  return s;
}

}  // namespace hewmesh::io
