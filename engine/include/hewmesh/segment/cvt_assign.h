// The assignment step of the CVT segmentation: every clustered voxel goes to its nearest generator by the
// edge-weighted distance of the paper's eq. (1),
//     dist²(f_i, c_k) = (f_i − c_k)² + 2 λ n̂_k(i),   n̂_k(i) = (m_i − count_k(i)) / m_i,
// where m_i is the number of in-region ω-ring neighbours of i and count_k(i) those labelled k (RingCounts;
// n̂ is a fraction, so λ does not depend on ω; n̂ = 0 for a voxel with no neighbour).
//
// The arithmetic is written so that a GLSL kernel reproduces it bit for bit: the edge term is
// table[m] · (m − count_k) with table[m] = float(2λ / m) precomputed in double (no division per voxel),
// and the squared distance is d·d + table[m]·float(m − count_k) in float, without fused multiply-add.
#pragma once
#include <hewmesh/segment/cvt_input.h>
#include <hewmesh/segment/ring_counts.h>

#include <cstdint>
#include <span>
#include <vector>

namespace hewmesh::segment {

// table[m] = float(2λ / m) for m = 1..ring_size, table[0] = 0: ring_size + 1 values. λ ≥ 0 (in [0, 1]²
// intensity units), ring_size ≥ 0.
std::vector<float> edge_weight_table(double lambda, int ring_size);

// dist²(f, c) of eq. (1) for a voxel with edge weight table[m] and not_in_k = m − count_k ring neighbours
// outside class k.
inline float cvt_distance2(float f, float c, float edge_weight, uint32_t not_in_k) {
  const float d = f - c;
  const float dd = d * d;
  const float e = edge_weight * static_cast<float>(not_in_k);
  return dd + e;
}

// One Jacobi sweep: next[i] = argmin_k dist²(g_i, c_k) + offsets[k] (the first minimum on ties) for every clustered
// voxel, from the counts of the current `labels`, and next[i] = 0 outside the region.
// Inputs: g, the n (bias-corrected) intensities; counts, the ring counts of `labels` (null: intensity
// only, no edge term); table, edge_weight_table for the counts' ring size (unread when counts is null);
// centroids, the L generators; labels, the n current labels (class indices). Outputs: next (n values) and
// `changed`, the ascending indices of the voxels whose label changed; returns changed.size(). The voxels
// are split into `threads` contiguous parts (0: all hardware threads); the result does not depend on it.
// offsets: empty (none, the paper's rule) or L per-class terms added to dist² in float after it (the
// volume-unbiased assignment, volume_assignment.h).
int64_t cvt_assign(const CvtInput& in, IntensityView g, const RingCounts* counts,
                   std::span<const float> table, std::span<const float> centroids, std::span<const uint8_t> labels,
                   std::span<uint8_t> next, std::vector<int64_t>& changed, int threads,
                   std::span<const float> offsets = {});

// The same sweep without the list of changed voxels (next differs from labels exactly there; see
// RingCounts::apply_changes(old, new)): returns their number only, and needs no memory beyond next.
int64_t cvt_assign(const CvtInput& in, IntensityView g, const RingCounts* counts,
                   std::span<const float> table, std::span<const float> centroids, std::span<const uint8_t> labels,
                   std::span<uint8_t> next, int threads, std::span<const float> offsets = {});

// The most classes cvt_assign_marked handles: a mark holds an old label + 1 in a label's high nibble.
inline constexpr std::size_t kMarkedClasses = 15;

// The same sweep in place, with no second label array: for L ≤ kMarkedClasses generators, labels[i]
// becomes the new label, and a voxel whose label changed is marked with its old one, labels[i] = new +
// 16 · (old + 1); labels of voxels outside the region are not touched. RingCounts::apply_marked_changes
// then brings the counts up to date and clears the marks. The counts read are those of the labels before
// the sweep (a Jacobi sweep: no voxel reads a neighbour's label), so the result equals cvt_assign's next.
// labels must hold unmarked labels < L on entry. Returns the number of voxels changed.
int64_t cvt_assign_marked(const CvtInput& in, IntensityView g, const RingCounts* counts,
                          std::span<const float> table, std::span<const float> centroids, std::span<uint8_t> labels,
                          int threads, std::span<const float> offsets = {});

}  // namespace hewmesh::segment
