// The update step of the CVT segmentation: the energy E(C; U) of the current partition U and generators
// C, and the sums from which the new generators follow, c_k = Σ_i w_ik g_i / Σ_i w_ik.
//
//  * k-means: E = Σ_i (g_i − c_{l(i)})², w_ik = 1 on the voxel's own class l(i), 0 elsewhere.
//  * EWCVT:   E = Σ_i dist²(g_i, c_{l(i)}) (eq. 1, cvt_assign.h), the same weights.
//  * HEWCVT:  E = Σ_i L / Σ_k dist⁻²(g_i, c_k) (eq. 2). For a fixed partition its minimiser in c_k is the
//    weighted mean with w_ik = dist⁻⁴_ik / (Σ_l dist⁻²_il)² = u_ik², u_ik = dist⁻²_ik / Σ_l dist⁻²_il the
//    harmonic soft membership. A voxel at distance 0 from a generator (the first such k; dist² ≤ 1e-36,
//    whose inverse would overflow a float) adds 0 to E and has u_ik = 1 there, 0 elsewhere (the limit).
//    A voxel's terms are computed in float, as the GPU kernel does (L + 1 divisions), and summed in double.
//
// Interior centroids (beyond the paper, HEWCVT with ring counts only): a voxel with a ring neighbour
// outside its own class is partial volume; it adds to E but not to the sums.
#pragma once
#include <hewmesh/segment/cvt_input.h>
#include <hewmesh/segment/ring_counts.h>
#include <hewmesh/segment/segment.h>

#include <span>
#include <vector>

namespace hewmesh::segment {

// Whether the update uses interior voxels only: p.interior_centroids for HEWCVT, never for the others.
bool interior_centroids(const SegmentParams& p);

struct CvtSums {
  double energy = 0;                 // E(C; U), in [0, 1]² intensity units
  std::vector<double> weighted_sum;  // Σ_i w_ik g_i per class (L values)
  std::vector<double> weight;        // Σ_i w_ik per class (L values)
};

// E(C; U) and the update sums for `method`. g: n intensities; counts: ring counts of `labels` (null, or
// method k-means: no edge term); table: edge_weight_table for the counts' ring size; centroids: L
// generators; labels: n class indices of U; interior: see above. Partial sums are kept per fixed chunk of
// voxels and added in chunk order, in double, so the result does not depend on `threads` (0 = all
// hardware threads).
CvtSums cvt_update(SegmentMethod method, const CvtInput& in, IntensityView g, const RingCounts* counts,
                   std::span<const float> table, std::span<const float> centroids, std::span<const uint8_t> labels,
                   int threads, bool interior = false);

// The new generators c_k = weighted_sum_k / weight_k (rounded to float); a class with no weight keeps its
// generator from `old` (L values).
std::vector<float> centroids_from_sums(const CvtSums& s, std::span<const float> old);

}  // namespace hewmesh::segment
