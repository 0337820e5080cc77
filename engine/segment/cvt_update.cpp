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

// HEWCVT: the harmonic energy and the weights u_ik² (a boundary voxel adds to the energy only). d2, inv:
// L values of scratch.
void add_harmonic_voxel(CvtSums& s, const VoxelTerm& v, std::span<const float> centroids, bool boundary,
                        std::vector<float>& d2, std::vector<double>& inv) {
  const int L = static_cast<int>(centroids.size());
  int zero = -1;
  for (int k = 0; k < L; ++k) {
    const uint32_t notk = v.w != 0.0f ? v.m - v.count[k] : 0u;
    d2[static_cast<std::size_t>(k)] = cvt_distance2(v.f, centroids[static_cast<std::size_t>(k)], v.w, notk);
    if (zero < 0 && d2[static_cast<std::size_t>(k)] <= 0.0f) zero = k;
  }
  if (zero >= 0) {  // dist = 0: the harmonic energy is 0 and all the membership is on that generator
    if (boundary) return;
    s.weighted_sum[static_cast<std::size_t>(zero)] += v.f;
    s.weight[static_cast<std::size_t>(zero)] += 1.0;
    return;
  }
  // L + 1 divisions: inv[k] = dist⁻², S = Σ inv, u_k = inv[k] / S.
  double S = 0;
  for (int k = 0; k < L; ++k) S += inv[static_cast<std::size_t>(k)] = 1.0 / double(d2[static_cast<std::size_t>(k)]);
  const double rS = 1.0 / S;
  s.energy += double(L) * rS;
  if (boundary) return;
  for (int k = 0; k < L; ++k) {
    const double uk = inv[static_cast<std::size_t>(k)] * rS;
    s.weighted_sum[static_cast<std::size_t>(k)] += uk * uk * v.f;
    s.weight[static_cast<std::size_t>(k)] += uk * uk;
  }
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
          s.weighted_sum.assign(Ls, 0.0);
          s.weight.assign(Ls, 0.0);
          std::vector<float> d2(Ls);
          std::vector<double> inv(Ls);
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
            if (method != SegmentMethod::HEWCVT) {
              add_hard_voxel(s, v, centroids);
              continue;
            }
            // A voxel with a ring neighbour outside its own class: partial volume, left out of the centroid sums.
            const bool boundary = interior && v.w != 0.0f && v.m != cnt[std::size_t(v.own)];
            add_harmonic_voxel(s, v, centroids, boundary, d2, inv);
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
