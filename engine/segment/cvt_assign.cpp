#include <hewmesh/error.h>
#include <hewmesh/segment/cvt_assign.h>

#include <algorithm>
#include <vector>

#include "../core/parallel.h"

namespace hewmesh::segment {

std::vector<float> edge_weight_table(double lambda, int ring_size) {
  std::vector<float> t(static_cast<std::size_t>(ring_size) + 1, 0.0f);
  for (int m = 1; m <= ring_size; ++m) t[static_cast<std::size_t>(m)] = static_cast<float>(2.0 * lambda / m);
  return t;
}

namespace {

// The sweep's loop over [b, e), with the edge term (kCounts), the offsets (kOffsets) and the class count
// (kL > 0: L = kL, the loop over the classes unrolls; 0: any L) decided once per sweep instead of per
// voxel; the arithmetic is the same either way.
template <bool kCounts, bool kOffsets, int kL, class Store, class Outside>
void sweep_range(const CvtInput& in, IntensityView g, const RingCounts* counts, std::span<const float> table,
                 std::span<const float> centroids, std::span<const float> offsets, int64_t b, int64_t e, int part,
                 Store& store, Outside& outside) {
  const int L = kL > 0 ? kL : static_cast<int>(centroids.size());
  uint32_t c[256] = {};  // voxel i's counts (0 without)
  float cent[256], off[256];
  for (int k = 0; k < L; ++k) {
    cent[k] = centroids[static_cast<std::size_t>(k)];
    off[k] = kOffsets ? offsets[static_cast<std::size_t>(k)] : 0.0f;
  }
  for (int64_t i = b; i < e; ++i) {
    const auto u = static_cast<std::size_t>(i);
    if (!in.inside[u]) {
      outside(u);
      continue;
    }
    const float f = g[u];
    uint32_t m = 0;
    float w = 0.0f;
    if constexpr (kCounts) {
      m = counts->counts_of(i, c);
      w = table[m];
    }
    int best = 0;
    float best_d = 0;
    for (int k = 0; k < L; ++k) {
      float d = cvt_distance2(f, cent[k], w, m - c[k]);
      if constexpr (kOffsets) d += off[k];
      if (k == 0 || d < best_d) {
        best = k;
        best_d = d;
      }
    }
    store(part, u, static_cast<uint8_t>(best));
  }
}

// The sweep; store(part, u, best) is called for every clustered voxel u with its new label, in ascending
// order within each of the `threads` contiguous parts, and outside(u) for the others.
template <class Store, class Outside>
void sweep(const CvtInput& in, IntensityView g, const RingCounts* counts, std::span<const float> table,
           std::span<const float> centroids, int threads, std::span<const float> offsets, Store&& store,
           Outside&& outside) {
  const int64_t n = in.grid.voxel_count();
  HEWMESH_ASSERT(centroids.size() <= 256 && (!counts || counts->classes() <= 256), "sweep: too many classes");
  core::detail::parallel_ranges(n, threads, [&](int64_t b, int64_t e, int part) {
    auto run = [&]<int kL>() {
      if (counts && !offsets.empty())
        sweep_range<true, true, kL>(in, g, counts, table, centroids, offsets, b, e, part, store, outside);
      else if (counts)
        sweep_range<true, false, kL>(in, g, counts, table, centroids, offsets, b, e, part, store, outside);
      else if (!offsets.empty())
        sweep_range<false, true, kL>(in, g, counts, table, centroids, offsets, b, e, part, store, outside);
      else
        sweep_range<false, false, kL>(in, g, counts, table, centroids, offsets, b, e, part, store, outside);
    };
    switch (centroids.size()) {
      case 2: run.template operator()<2>(); break;
      case 3: run.template operator()<3>(); break;
      case 4: run.template operator()<4>(); break;
      case 5: run.template operator()<5>(); break;
      default: run.template operator()<0>(); break;
    }
  });
}

// The two-array sweep: next from labels; changed(part, i) for every voxel whose label changes.
template <class Changed>
void sweep_into(const CvtInput& in, IntensityView g, const RingCounts* counts, std::span<const float> table,
                std::span<const float> centroids, std::span<const uint8_t> labels, std::span<uint8_t> next,
                int threads, std::span<const float> offsets, Changed&& changed) {
  sweep(
      in, g, counts, table, centroids, threads, offsets,
      [&](int part, std::size_t u, uint8_t best) {
        next[u] = best;
        if (best != labels[u]) changed(part, static_cast<int64_t>(u));
      },
      [&](std::size_t u) { next[u] = 0; });
}

}  // namespace

int64_t cvt_assign(const CvtInput& in, IntensityView g, const RingCounts* counts, std::span<const float> table,
                   std::span<const float> centroids, std::span<const uint8_t> labels, std::span<uint8_t> next,
                   std::vector<int64_t>& changed, int threads, std::span<const float> offsets) {
  threads = core::detail::resolve_threads(threads);
  std::vector<std::vector<int64_t>> parts(static_cast<std::size_t>(threads));
  sweep_into(in, g, counts, table, centroids, labels, next, threads, offsets,
             [&](int part, int64_t i) { parts[static_cast<std::size_t>(part)].push_back(i); });
  changed.clear();
  for (auto& p : parts) changed.insert(changed.end(), p.begin(), p.end());
  return static_cast<int64_t>(changed.size());
}

int64_t cvt_assign(const CvtInput& in, IntensityView g, const RingCounts* counts, std::span<const float> table,
                   std::span<const float> centroids, std::span<const uint8_t> labels, std::span<uint8_t> next,
                   int threads, std::span<const float> offsets) {
  threads = core::detail::resolve_threads(threads);
  std::vector<int64_t> count(static_cast<std::size_t>(threads), 0);  // one per part: no sharing
  sweep_into(in, g, counts, table, centroids, labels, next, threads, offsets,
             [&](int part, int64_t) { ++count[static_cast<std::size_t>(part)]; });
  int64_t total = 0;
  for (const int64_t c : count) total += c;
  return total;
}

int64_t cvt_assign_marked(const CvtInput& in, IntensityView g, const RingCounts* counts, std::span<const float> table,
                          std::span<const float> centroids, std::span<uint8_t> labels, int threads,
                          std::span<const float> offsets) {
  HEWMESH_ASSERT(centroids.size() <= kMarkedClasses, "cvt_assign_marked: more classes than a mark holds");
  threads = core::detail::resolve_threads(threads);
  std::vector<int64_t> count(static_cast<std::size_t>(threads), 0);
  sweep(
      in, g, counts, table, centroids, threads, offsets,
      [&](int part, std::size_t u, uint8_t best) {
        const uint8_t old = labels[u];
        if (best == old) return;
        labels[u] = static_cast<uint8_t>(best | ((old + 1) << 4));
        ++count[static_cast<std::size_t>(part)];
      },
      [](std::size_t) {});
  int64_t total = 0;
  for (const int64_t c : count) total += c;
  return total;
}

}  // namespace hewmesh::segment
