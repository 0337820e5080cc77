#include <hewmesh/segment/kmeans_1d.h>

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace hewmesh::segment {

Histogram1D histogram_1d(const CvtInput& in, int kBins) {
  std::vector<double> count(kBins, 0.0), sum(kBins, 0.0);
  for (std::size_t i = 0; i < in.f.size(); ++i) {
    if (!in.inside[i]) continue;
    const int b = std::clamp(static_cast<int>(in.f[i] * kBins), 0, kBins - 1);
    count[static_cast<std::size_t>(b)] += 1.0;
    sum[static_cast<std::size_t>(b)] += in.f[i];
  }
  Histogram1D h;
  for (int b = 0; b < kBins; ++b)
    if (count[static_cast<std::size_t>(b)] > 0) {
      h.value.push_back(sum[static_cast<std::size_t>(b)] / count[static_cast<std::size_t>(b)]);
      h.count.push_back(count[static_cast<std::size_t>(b)]);
      h.sum.push_back(sum[static_cast<std::size_t>(b)]);
    }
  return h;
}

namespace {

// The clusters of a 1-D k-means on sorted bins as runs of bins: split[k] is the first bin of cluster
// k + 1 (k = 0..L−2), with prefix sums of the bins' counts (pn), sums (ps) and squared sums (pq).
struct BinRuns {
  const Histogram1D& h;
  std::size_t L, B;
  std::vector<double> pn, ps, pq;
  std::vector<float> c;
  std::vector<std::size_t> split;

  BinRuns(const Histogram1D& hist, std::vector<float> centroids)
      : h(hist), L(centroids.size()), B(hist.value.size()), pn(B + 1, 0.0), ps(B + 1, 0.0), pq(B + 1, 0.0),
        c(std::move(centroids)), split(L > 0 ? L - 1 : 0, 0) {
    for (std::size_t j = 0; j < B; ++j) {
      pn[j + 1] = pn[j] + h.count[j];
      ps[j + 1] = ps[j] + h.sum[j];
      pq[j + 1] = pq[j] + h.count[j] * h.value[j] * h.value[j];
    }
    std::sort(c.begin(), c.end());
  }
  // Bins [b0, b1) of cluster k.
  void range(std::size_t k, std::size_t* b0, std::size_t* b1) const {
    *b0 = k ? split[k - 1] : 0;
    *b1 = k + 1 < L ? split[k] : B;
  }
  // The nearest-centroid splits of the (sorted) centroids: the first bin nearer to c[k+1] than to c[k].
  void find_splits() {
    for (std::size_t k = 0; k + 1 < L; ++k) {
      const double lo = c[k], hi = c[k + 1];
      const std::size_t from = k ? split[k - 1] : 0;
      split[k] = static_cast<std::size_t>(
          std::partition_point(h.value.begin() + static_cast<std::ptrdiff_t>(from), h.value.end(),
                               [&](double v) { return !(std::abs(v - hi) < std::abs(v - lo)); }) -
          h.value.begin());
    }
  }
  // Each non-empty cluster's centroid to the mean of its bins.
  void means() {
    for (std::size_t k = 0; k < L; ++k) {
      std::size_t b0, b1;
      range(k, &b0, &b1);
      const double n = pn[b1] - pn[b0];
      if (n > 0) c[k] = static_cast<float>((ps[b1] - ps[b0]) / n);
    }
  }
  // Squared error of bins [b0, b1) about their mean.
  double cost(std::size_t b0, std::size_t b1) const {
    const double n = pn[b1] - pn[b0];
    if (n <= 0) return 0.0;
    const double sm = ps[b1] - ps[b0];
    return (pq[b1] - pq[b0]) - sm * sm / n;
  }
  // Coordinate descent on the splits: each to its best position between its neighbours, until none moves.
  void polish_splits() {
    for (int sweep = 0; sweep < 10000; ++sweep) {
      bool moved = false;
      for (std::size_t k = 0; k + 1 < L; ++k) {
        const std::size_t lo = k ? split[k - 1] : 0, hi = k + 2 < L ? split[k + 1] : B;
        std::size_t best = split[k];
        double best_cost = cost(lo, best) + cost(best, hi);
        for (std::size_t q = lo; q <= hi; ++q) {
          const double v = cost(lo, q) + cost(q, hi);
          if (v < best_cost - 1e-12 * std::abs(best_cost)) {
            best_cost = v;
            best = q;
          }
        }
        if (best != split[k]) {
          split[k] = best;
          moved = true;
        }
      }
      if (!moved) break;
    }
  }
  // Σ_bins count · (value − c_k)² with the current runs and centroids.
  double energy() const {
    double e = 0;
    for (std::size_t k = 0; k < L; ++k) {
      std::size_t b0, b1;
      range(k, &b0, &b1);
      const double n = pn[b1] - pn[b0], sm = ps[b1] - ps[b0], ck = c[k];
      e += (pq[b1] - pq[b0]) - 2.0 * ck * sm + ck * ck * n;
    }
    return e;
  }
};

}  // namespace

std::vector<float> lloyd_1d(const Histogram1D& h, std::vector<float> c, int max_iterations, bool polish, double* sse) {
  BinRuns runs(h, std::move(c));
  std::vector<std::size_t> prev;
  for (int it = 0; it < max_iterations; ++it) {
    runs.find_splits();
    if (it > 0 && runs.split == prev) break;
    prev = runs.split;
    runs.means();
    std::sort(runs.c.begin(), runs.c.end());
  }
  runs.find_splits();
  if (polish) {
    runs.polish_splits();
    runs.means();
  }
  if (sse) *sse = runs.energy();
  return std::move(runs.c);
}

std::vector<float> kmeans_1d_refine(const CvtInput& in, std::vector<float> c, int max_iterations) {
  return lloyd_1d(histogram_1d(in), std::move(c), max_iterations, false, nullptr);
}

}  // namespace hewmesh::segment
