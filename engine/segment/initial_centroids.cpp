#include <hewmesh/error.h>
#include <hewmesh/segment/cvt_update.h>
#include <hewmesh/segment/initial_centroids.h>
#include <hewmesh/segment/kmeans_1d.h>

#include <algorithm>
#include <limits>
#include <random>
#include <string>

namespace hewmesh::segment {

namespace {

// The intensities of L random clustered voxels with distinct intensities, drawn from `rng`.
std::vector<float> random_centroids(const CvtInput& in, int L, std::mt19937_64& rng) {
  std::uniform_int_distribution<int64_t> pick(0, static_cast<int64_t>(in.f.size()) - 1);
  std::vector<float> c;
  for (int64_t tries = 0; static_cast<int>(c.size()) < L && tries < 200000; ++tries) {
    const auto i = static_cast<std::size_t>(pick(rng));
    if (!in.inside[i]) continue;
    const float v = in.f[i];
    if (std::find(c.begin(), c.end(), v) == c.end()) c.push_back(v);
  }
  if (static_cast<int>(c.size()) < L)
    fail(ErrorKind::InvalidInput, "could not find " + std::to_string(L) +
                                      " voxels with distinct intensities for the random initialisation (fewer distinct "
                                      "intensities than --classes?)");
  std::sort(c.begin(), c.end());
  return c;
}

constexpr int kRandomStartCoarseBins = 64;

}  // namespace

std::vector<float> quantile_centroids(const CvtInput& in, int L) {
  constexpr int kBins = 4096;
  std::vector<int64_t> count(kBins, 0);
  std::vector<double> sum(kBins, 0.0);
  for (std::size_t i = 0; i < in.f.size(); ++i) {
    if (!in.inside[i]) continue;
    const int b = std::min(kBins - 1, static_cast<int>(in.f[i] * kBins));
    ++count[static_cast<std::size_t>(b)];
    sum[static_cast<std::size_t>(b)] += in.f[i];
  }
  std::vector<float> c;
  const auto dominant = std::max_element(count.begin(), count.end()) - count.begin();
  int64_t total = in.clustered;
  int first = 0;
  if (count[static_cast<std::size_t>(dominant)] * L > in.clustered) {
    c.push_back(static_cast<float>(sum[static_cast<std::size_t>(dominant)] / double(count[static_cast<std::size_t>(dominant)])));
    total -= count[static_cast<std::size_t>(dominant)];
    count[static_cast<std::size_t>(dominant)] = 0;
    first = 1;
  }
  const int rest = L - first;
  int64_t acc = 0;
  std::size_t b = 0;
  for (int k = 0; k < rest && total > 0; ++k) {
    const double target = (k + 0.5) / rest * double(total);
    while (b + 1 < count.size() && double(acc + count[b]) < target) acc += count[b++];
    while (b + 1 < count.size() && count[b] == 0) ++b;
    c.push_back(count[b] ? static_cast<float>(sum[b] / double(count[b])) : static_cast<float>((b + 0.5) / kBins));
  }
  while (static_cast<int>(c.size()) < L) c.push_back(1.0f);
  std::sort(c.begin(), c.end());
  // Equal quantiles (few distinct intensities) are pulled apart so that no two generators coincide.
  for (int k = 1; k < L; ++k)
    if (c[static_cast<std::size_t>(k)] <= c[static_cast<std::size_t>(k - 1)])
      c[static_cast<std::size_t>(k)] = c[static_cast<std::size_t>(k - 1)] + 1.0f / (4.0f * static_cast<float>(L));
  return c;
}

std::vector<float> histogram_centroids(const CvtInput& in, int L) {
  constexpr int B = 256;
  std::vector<double> n(B + 1, 0), s(B + 1, 0), q(B + 1, 0);  // prefix sums over bins
  for (std::size_t i = 0; i < in.f.size(); ++i) {
    if (!in.inside[i]) continue;
    const int b = std::min(B - 1, static_cast<int>(in.f[i] * B));
    n[static_cast<std::size_t>(b) + 1] += 1;
    s[static_cast<std::size_t>(b) + 1] += in.f[i];
    q[static_cast<std::size_t>(b) + 1] += double(in.f[i]) * in.f[i];
  }
  for (std::size_t b = 1; b <= B; ++b) {
    n[b] += n[b - 1];
    s[b] += s[b - 1];
    q[b] += q[b - 1];
  }
  auto cost = [&](int i, int j) {  // bins [i, j)
    const double cn = n[static_cast<std::size_t>(j)] - n[static_cast<std::size_t>(i)];
    if (cn <= 0) return 0.0;
    const double cs = s[static_cast<std::size_t>(j)] - s[static_cast<std::size_t>(i)];
    return q[static_cast<std::size_t>(j)] - q[static_cast<std::size_t>(i)] - cs * cs / cn;
  };
  const int K = std::min(L, B);
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<std::vector<double>> D(static_cast<std::size_t>(K) + 1, std::vector<double>(B + 1, inf));
  std::vector<std::vector<int>> arg(static_cast<std::size_t>(K) + 1, std::vector<int>(B + 1, 0));
  D[0][0] = 0;
  for (int k = 1; k <= K; ++k)
    for (int j = k; j <= B; ++j)
      for (int i = k - 1; i < j; ++i) {
        const double v = D[static_cast<std::size_t>(k - 1)][static_cast<std::size_t>(i)] + cost(i, j);
        if (v < D[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)]) {
          D[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)] = v;
          arg[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)] = i;
        }
      }
  std::vector<float> c;
  for (int k = K, j = B; k >= 1; --k) {
    const int i = arg[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)];
    const double cn = n[static_cast<std::size_t>(j)] - n[static_cast<std::size_t>(i)];
    const double cs = s[static_cast<std::size_t>(j)] - s[static_cast<std::size_t>(i)];
    c.push_back(cn > 0 ? static_cast<float>(cs / cn) : static_cast<float>((i + j) * 0.5 / B));
    j = i;
  }
  while (static_cast<int>(c.size()) < L) c.push_back(1.0f);
  std::sort(c.begin(), c.end());
  for (int k = 1; k < L; ++k)
    if (c[static_cast<std::size_t>(k)] <= c[static_cast<std::size_t>(k - 1)])
      c[static_cast<std::size_t>(k)] = c[static_cast<std::size_t>(k - 1)] + 1.0f / (4.0f * static_cast<float>(L));
  return c;
}

std::vector<float> random_start(const CvtInput& in, int classes, uint64_t seed, int candidates) {
  std::mt19937_64 rng(seed);
  if (candidates <= 0) return random_centroids(in, classes, rng);
  // Coarse to fine: the candidates descend on a 64-bin histogram, whose k-means energy has few local
  // minima (a 4096-bin one has many shallow ones, and small differences in the start grow in the bias fit
  // and HEWCVT); the best is then refined on the 4096 bins.
  const Histogram1D coarse = histogram_1d(in, kRandomStartCoarseBins);
  std::vector<float> best;
  double best_sse = std::numeric_limits<double>::infinity();
  for (int t = 0; t < candidates; ++t) {
    double sse = 0;
    std::vector<float> c = lloyd_1d(coarse, random_centroids(in, classes, rng), 1000000, true, &sse);
    if (sse < best_sse) {  // the first of equal energies wins
      best_sse = sse;
      best = std::move(c);
    }
  }
  return lloyd_1d(histogram_1d(in), std::move(best), 1000000, true, nullptr);
}

std::vector<float> initial_centroids(const CvtInput& in, const SegmentParams& p) {
  switch (p.init) {
    case SegmentInit::Random:
      return random_start(in, p.classes, p.seed, p.bias || interior_centroids(p) ? p.random_candidates : 0);
    case SegmentInit::Quantile: return quantile_centroids(in, p.classes);
    case SegmentInit::Histogram: return histogram_centroids(in, p.classes);
  }
  return histogram_centroids(in, p.classes);
}

}  // namespace hewmesh::segment
