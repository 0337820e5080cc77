#include <hewmesh/segment/volume_assignment.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <cstdlib>
#include <cstring>


#include "../core/parallel.h"

namespace hewmesh::segment {

namespace {

// Voxels per chunk of the counting passes (sums of integers: exact in any order).
constexpr std::size_t kCountChunk = std::size_t{1} << 18;

// The clustered voxels per label (L values) of `labels`.
std::vector<double> class_counts(const CvtInput& in, std::span<const uint8_t> labels, std::size_t L) {
  std::vector<double> n(L, 0.0);
  core::detail::for_fixed_chunks<std::vector<int64_t>>(
      labels.size(), kCountChunk,
      [&](std::size_t b, std::size_t e, std::vector<int64_t>& c) {
        c.assign(256, 0);
        for (std::size_t i = b; i < e; ++i)
          if (in.inside[i]) ++c[labels[i]];
      },
      [&](const std::vector<int64_t>& c) {
        for (std::size_t k = 0; k < L; ++k) n[k] += double(c[k]);
      });
  return n;
}

// The tissue classes in centroid order (the masked background left out).
std::vector<int> tissue_order(std::span<const float> centroids, int background) {
  std::vector<int> order(centroids.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return centroids[std::size_t(a)] < centroids[std::size_t(b)]; });
  order.erase(std::remove(order.begin(), order.end(), background), order.end());
  return order;
}

// The intensity histogram of the tissue voxels (the masked background left out), for the voxel density
// at a threshold.
struct Density {
  double lo = 0, width = 1;
  std::vector<double> h;

  Density(const CvtInput& in, IntensityView g, std::span<const uint8_t> labels, int background) : h(2048, 0.0) {
    auto tissue = [&](std::size_t i) { return in.inside[i] && int(labels[i]) != background; };
    double mn = 1e300, mx = -1e300;
    core::detail::for_fixed_chunks<std::pair<double, double>>(
        labels.size(), kCountChunk,
        [&](std::size_t b, std::size_t e, std::pair<double, double>& r) {
          r = {1e300, -1e300};
          for (std::size_t i = b; i < e; ++i)
            if (tissue(i)) r = {std::min(r.first, double(g[i])), std::max(r.second, double(g[i]))};
        },
        [&](const std::pair<double, double>& r) { mn = std::min(mn, r.first), mx = std::max(mx, r.second); });
    lo = mn;
    width = mx > mn ? (mx - mn) / double(h.size()) : 1.0;
    core::detail::for_fixed_chunks<std::vector<int64_t>>(
        labels.size(), kCountChunk,
        [&](std::size_t b, std::size_t e, std::vector<int64_t>& c) {
          c.assign(h.size(), 0);
          for (std::size_t i = b; i < e; ++i)
            if (tissue(i)) ++c[bin(g[i])];
        },
        [&](const std::vector<int64_t>& c) {
          for (std::size_t k = 0; k < h.size(); ++k) h[k] += double(c[k]);
        });
  }
  std::size_t bin(double v) const { return std::size_t(std::clamp(int((v - lo) / width), 0, int(h.size()) - 1)); }
  // Voxels per unit intensity within ±half of t, at least 1.
  double at(double t, double half) const {
    double n = 0;
    for (std::size_t b = bin(t - half); b <= bin(t + half); ++b) n += h[b];
    return std::max(1.0, n / (2 * half));
  }
};

}  // namespace

VolumeAssignment assign_to_volumes(const CvtInput& in, IntensityView g, std::span<const float> centroids,
                                   const PvVolumes& targets, std::span<const uint8_t> labels, const VolumeSweep& sweep,
                                   const VolumeAssignmentParams& p) {
  const std::size_t L = centroids.size();
  VolumeAssignment out;
  out.offsets.assign(L, 0.0f);
  const std::vector<int> order = tissue_order(centroids, targets.background);
  if (!targets.estimated || order.size() < 2 || targets.chain_voxels == 0) return out;
  const std::size_t m = order.size();
  const std::vector<uint8_t> before(labels.begin(), labels.end());
  const Density density(in, g, labels, targets.background);
  const double N = double(targets.chain_voxels);
  std::vector<double> shift(m - 1, 0.0);  // threshold shift per boundary (positive: more of the darker side)
  std::vector<double> last_gap;           // the gaps before the last sweep
  std::span<const uint8_t> now = labels;
  for (int round = 0;; ++round) {
    const std::vector<double> n = class_counts(in, now, L);
    double target_cum = 0, count_cum = 0, worst = 0;
    std::vector<double> gap(m - 1);
    for (std::size_t r = 0; r + 1 < m; ++r) {
      target_cum += targets.voxels[std::size_t(order[r])];
      count_cum += n[std::size_t(order[r])];
      gap[r] = target_cum - count_cum;
      worst = std::max(worst, std::abs(gap[r]) / N);
    }
    out.max_gap = worst;
    if (worst <= p.tolerance) {
      out.stop = "tolerance";
      break;
    }
    if (round >= p.rounds) {
      out.stop = "rounds";
      break;
    }
    std::vector<double> next(m - 1);
    bool bound = !last_gap.empty();
    for (std::size_t r = 0; r + 1 < m; ++r) {
      const double ca = centroids[std::size_t(order[r])], cb = centroids[std::size_t(order[r + 1])];
      const double mid = 0.5 * (ca + cb), limit = p.max_shift * (cb - ca);
      const double want = shift[r] + gap[r] / density.at(mid + shift[r], 0.05 * (cb - ca));
      next[r] = std::clamp(want, -limit, limit);
      // Settled: within tolerance, or held at its bound (the shift stays) and barely moved by the last sweep.
      const bool held = next[r] == shift[r] && std::abs(want) > limit;
      if (std::abs(gap[r]) / N > p.tolerance && !(held && std::abs(gap[r] - last_gap[r]) / N < p.stall * p.tolerance))
        bound = false;
    }
    if (bound) {
      out.stop = "bound";
      break;
    }
    last_gap = gap;
    float beta = 0.0f;
    for (std::size_t r = 0; r + 1 < m; ++r) {
      const double ca = centroids[std::size_t(order[r])], cb = centroids[std::size_t(order[r + 1])];
      shift[r] = next[r];
      out.offsets[std::size_t(order[r])] = beta;
      beta += static_cast<float>(2.0 * (cb - ca) * shift[r]);
    }
    out.offsets[std::size_t(order[m - 1])] = beta;
    now = sweep(out.offsets);
    out.rounds = round + 1;
  }
  core::detail::for_fixed_chunks<int64_t>(
      now.size(), kCountChunk,
      [&](std::size_t b, std::size_t e, int64_t& c) {
        c = 0;
        for (std::size_t i = b; i < e; ++i) c += now[i] != before[i];
      },
      [&](int64_t c) { out.changed += c; });
  return out;
}

}  // namespace hewmesh::segment
