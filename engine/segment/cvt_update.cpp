#include <hewmesh/segment/cvt_assign.h>
#include <hewmesh/segment/cvt_update.h>

#include <algorithm>

#include "../core/parallel.h"

namespace hewmesh::segment {

bool interior_centroids(const SegmentParams& p) {
  return p.interior_centroids && p.method == SegmentMethod::HEWCVT;
}

namespace {

// One voxel of the current partition: its intensity f, own class, in-region ring size m, edge weight w
// (w = 0: no edge term) and its L ring counts (decoded once; all 0 without counts).
struct VoxelTerm {
  float f;
  int own;
  uint32_t m;
  float w;
  const uint32_t* count;
};

// k-means and EWCVT: the distance to the own generator, and weight 1 on the own class.
void add_hard_voxel(CvtSums& s, const VoxelTerm& v, std::span<const float> centroids) {
  const uint32_t notk = v.w != 0.0f ? v.m - v.count[v.own] : 0u;
  s.energy += cvt_distance2(v.f, centroids[static_cast<std::size_t>(v.own)], v.w, notk);
  s.weighted_sum[static_cast<std::size_t>(v.own)] += v.f;
  s.weight[static_cast<std::size_t>(v.own)] += 1.0;
}

// A squared distance at or below this counts as 0 (its inverse would overflow a float).
constexpr float kZeroDistance2 = 1e-36f;

// HEWCVT's per-voxel terms for L generators, in float as the GPU kernel computes them: the harmonic
// energy L / S and the weights u_k² = (dist⁻²_k / S)², S = Σ_k dist⁻²_k (L + 1 divisions), added in
// double in voxel order to energy, sum_f (u_k² f) and sum_w (u_k²). A voxel at distance 0 from a generator
// (the first such k) adds 0 to the energy and weight 1 there; a boundary voxel adds to the energy only.
// d2, inv: L floats of scratch.
inline void add_harmonic_voxel(int L, float f, const float* cent, float w, uint32_t m, const uint32_t* count,
                               bool boundary, float* d2, float* inv, double& energy, double* sum_f, double* sum_w) {
  int zero = -1;
  for (int k = 0; k < L; ++k) d2[k] = cvt_distance2(f, cent[k], w, w != 0.0f ? m - count[k] : 0u);
  for (int k = 0; k < L; ++k)
    if (zero < 0 && d2[k] <= kZeroDistance2) zero = k;
  if (zero >= 0) {
    if (boundary) return;
    sum_f[zero] += f;
    sum_w[zero] += 1.0;
    return;
  }
  float S = 0.0f;
  for (int k = 0; k < L; ++k) S += inv[k] = 1.0f / d2[k];
  const float rS = 1.0f / S;
  energy += double(float(L) * rS);
  if (boundary) return;
  for (int k = 0; k < L; ++k) {
    const float uk = inv[k] * rS, u2 = uk * uk;
    sum_f[k] += double(u2 * f);
    sum_w[k] += double(u2);
  }
}

// The HEWCVT sums of the voxels [b, e) into s. kL > 0: L = kL known at compile time (the loops over the
// classes unroll); 0: any L ≤ 256. The same arithmetic either way.
template <int kL>
void harmonic_chunk(const CvtInput& in, IntensityView g, const RingCounts* counts, std::span<const float> table,
                    std::span<const float> centroids, std::span<const uint8_t> labels, bool interior, std::size_t b,
                    std::size_t e, CvtSums& s) {
  const int L = kL > 0 ? kL : static_cast<int>(centroids.size());
  float cent[256], d2[256], inv[256];
  double sum_f[256] = {}, sum_w[256] = {}, energy = 0;
  uint32_t cnt[256] = {};
  for (int k = 0; k < L; ++k) cent[k] = centroids[static_cast<std::size_t>(k)];
  for (std::size_t u = b; u < e; ++u) {
    if (!in.inside[u]) continue;
    uint32_t m = 0;
    float w = 0.0f;
    if (counts) {
      m = counts->counts_of(static_cast<int64_t>(u), cnt);
      w = table[m];
    }
    // A voxel with a ring neighbour outside its own class: partial volume, left out of the centroid sums.
    const bool boundary = interior && w != 0.0f && m != cnt[labels[u]];
    add_harmonic_voxel(L, g[u], cent, w, m, cnt, boundary, d2, inv, energy, sum_f, sum_w);
  }
  s.energy = energy;
  s.weighted_sum.assign(sum_f, sum_f + L);
  s.weight.assign(sum_w, sum_w + L);
}

// Voxels per partial sum: fixed, so that the sums (and the segmentation) do not depend on the thread count.
constexpr std::size_t kSumChunk = std::size_t{1} << 16;

}  // namespace

CvtSums cvt_update(SegmentMethod method, const CvtInput& in, IntensityView g, const RingCounts* counts,
                   std::span<const float> table, std::span<const float> centroids, std::span<const uint8_t> labels,
                   int threads, bool interior) {
  const int64_t n = in.grid.voxel_count();
  const auto Ls = centroids.size();
  CvtSums total;
  total.weighted_sum.assign(Ls, 0.0);
  total.weight.assign(Ls, 0.0);
  // Sums by fixed chunks merged in order: the same for any thread count.
  core::detail::with_threads(threads, [&] {
    core::detail::for_fixed_chunks<CvtSums>(
        static_cast<std::size_t>(n), kSumChunk,
        [&](std::size_t b, std::size_t e, CvtSums& s) {
          if (method == SegmentMethod::HEWCVT) {
            const RingCounts* c = counts;
            switch (Ls) {
              case 2: harmonic_chunk<2>(in, g, c, table, centroids, labels, interior, b, e, s); return;
              case 3: harmonic_chunk<3>(in, g, c, table, centroids, labels, interior, b, e, s); return;
              case 4: harmonic_chunk<4>(in, g, c, table, centroids, labels, interior, b, e, s); return;
              case 5: harmonic_chunk<5>(in, g, c, table, centroids, labels, interior, b, e, s); return;
              case 6: harmonic_chunk<6>(in, g, c, table, centroids, labels, interior, b, e, s); return;
              default: harmonic_chunk<0>(in, g, c, table, centroids, labels, interior, b, e, s); return;
            }
          }
          s.weighted_sum.assign(Ls, 0.0);
          s.weight.assign(Ls, 0.0);
          std::vector<uint32_t> cnt(std::max<std::size_t>(Ls, counts ? std::size_t(counts->classes()) : 0), 0u);
          const bool edges = counts && method != SegmentMethod::KMeans;
          for (auto i = static_cast<int64_t>(b); i < static_cast<int64_t>(e); ++i) {
            const auto u = static_cast<std::size_t>(i);
            if (!in.inside[u]) continue;
            VoxelTerm v{g[u], labels[u], 0, 0.0f, cnt.data()};
            if (edges) {
              v.m = counts->counts_of(i, cnt.data());
              v.w = table[v.m];
            }
            add_hard_voxel(s, v, centroids);
          }
        },
        [&](const CvtSums& p) {  // in chunk order
          total.energy += p.energy;
          for (std::size_t k = 0; k < Ls; ++k) {
            total.weighted_sum[k] += p.weighted_sum[k];
            total.weight[k] += p.weight[k];
          }
        });
  });
  return total;
}

std::vector<float> centroids_from_sums(const CvtSums& s, std::span<const float> old) {
  std::vector<float> c(old.begin(), old.end());
  for (std::size_t k = 0; k < c.size(); ++k)
    if (s.weight[k] > 0) c[k] = static_cast<float>(s.weighted_sum[k] / s.weight[k]);
  return c;
}

}  // namespace hewmesh::segment
