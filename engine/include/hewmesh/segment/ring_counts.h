// ω-ring neighbourhood label counts for the edge-weighted CVT distance (paper section 2, eq. 1).
//
// The ω-ring of voxel i is every voxel i + d with integer offset d ≠ 0, |d| ≤ ω (Euclidean, in voxel
// index units, as in the paper; ω = 3 gives 122 neighbours). RingCounts keeps, for every voxel inside
// the clustered region, how many ring neighbours inside the region carry each label: L counters per
// voxel of b = bit_width(ring size) bits each. When L · b ≤ 16 (ω = 1, b = 3, up to 5 classes) the L
// counters are packed into one uint16 per voxel (2 bytes); otherwise they are uint8 when the ring has at
// most 255 neighbours (ω ≤ 3: 6, 32 or 122; n × L bytes) and uint16 beyond (ω ≤ 10 gives at most
// 4 168; n × L × 2 bytes). The number of in-region ring neighbours, m_i, is not stored: every
// in-region neighbour carries one of the L labels, so m_i = Σ_k count_k(i).
// The counts are built once and then updated incrementally from the voxels whose label changed (a list,
// or found by comparing the old and new labels): after the first iterations few labels change, so an
// iteration costs O(changed × ring) plus, without a list, one pass over the labels instead of
// O(n × ring). Updates run on `threads` threads, each owning a z-slab of target voxels (no atomics).
#pragma once
#include <hewmesh/segment/cluster_mask.h>
#include <hewmesh/volume.h>

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace hewmesh::segment {

// The offsets of the ω-ring, in a fixed order (z, then y, then x ascending). ω must be in [1, 10].
std::vector<std::array<int, 3>> ring_offsets(int omega);

// Clears the marks of cvt_assign_marked (cvt_assign.h): labels[i] &= 15 (threads: 0 = all).
void clear_label_marks(std::span<uint8_t> labels, int threads);

class RingCounts {
 public:
  // inside: n flags (1 = clustered voxel); labels of voxels outside are ignored.
  RingCounts(const Grid& grid, ClusterFlags inside, int classes, int omega, int threads);

  // Recount every voxel from scratch from `labels` (n values in [0, classes)).
  void recount(std::span<const uint8_t> labels);
  // Voxels `changed` (ascending linear indices, inside) went from old_labels[i] to new_labels[i].
  void apply_changes(std::span<const int64_t> changed, std::span<const uint8_t> old_labels,
                     std::span<const uint8_t> new_labels);
  // The same update with the changed voxels found by comparing old_labels and new_labels (n values each)
  // on the clustered voxels, so that no list is needed; the counts come out the same.
  void apply_changes(std::span<const uint8_t> old_labels, std::span<const uint8_t> new_labels);
  // The same update from labels marked by cvt_assign_marked (cvt_assign.h): a voxel with labels[i] ≥ 16
  // went from (labels[i] >> 4) − 1 to labels[i] & 15. Clears the marks (labels[i] &= 15 everywhere).
  void apply_marked_changes(std::span<uint8_t> labels);

  int classes() const { return classes_; }
  int omega() const { return omega_; }
  int ring_size() const { return static_cast<int>(offsets_.size()); }
  // Whether the L counters of a voxel are packed into one uint16 (L · b ≤ 16), and, if not, whether
  // each is a uint16 (ring of more than 255 neighbours) rather than a uint8.
  bool packed() const { return bits_ > 0; }
  bool wide() const { return wide_; }
  // Count of ring neighbours of voxel i with label k, and of all in-region ring neighbours (the sum of
  // the L counts; 0 outside the region).
  uint32_t count(int64_t i, int k) const {
    if (bits_) return (uint32_t{packed_counts_[static_cast<std::size_t>(i)]} >> (k * bits_)) & mask_;
    std::size_t a = static_cast<std::size_t>(i) * static_cast<std::size_t>(classes_) + static_cast<std::size_t>(k);
    return wide_ ? uint32_t{wide_counts_[a]} : uint32_t{narrow_counts_[a]};
  }
  uint32_t valid(int64_t i) const {
    uint32_t m = 0;
    for (int k = 0; k < classes_; ++k) m += count(i, k);
    return m;
  }
  // Every count(i, k) into out[0..L) and their sum valid(i), decoding voxel i's storage once (the
  // sweeps read all L counts of each voxel: one word to unpack instead of L + L lookups).
  uint32_t counts_of(int64_t i, uint32_t* out) const {
    uint32_t m = 0;
    if (bits_) {
      uint32_t w = packed_counts_[static_cast<std::size_t>(i)];
      for (int k = 0; k < classes_; ++k, w >>= bits_) m += out[k] = w & mask_;
      return m;
    }
    const std::size_t a = static_cast<std::size_t>(i) * static_cast<std::size_t>(classes_);
    for (int k = 0; k < classes_; ++k)
      m += out[k] = wide_ ? uint32_t{wide_counts_[a + static_cast<std::size_t>(k)]} : uint32_t{narrow_counts_[a + static_cast<std::size_t>(k)]};
    return m;
  }
  // Copies for tests: every voxel's valid(i), and every count(i, k) (voxel-major, L per voxel).
  std::vector<uint16_t> valid_counts() const;
  std::vector<uint16_t> counts() const;

 private:
  template <class F>
  void for_each_ring_neighbour(int64_t i, int64_t zlo, int64_t zhi, F&& f) const;
  template <class T>
  void recount_into(std::vector<T>& counts, std::span<const uint8_t> labels);
  template <class Visit, class Pair>
  void apply_changes_with(Visit&& visit_changed, Pair&& pair_of);
  template <class Visit, class Pair, class Update>
  void apply_changes_to(Visit&& visit_changed, Pair&& pair_of, Update&& update);
  Grid grid_;
  ClusterFlags inside_;
  int classes_, omega_, threads_;
  std::vector<std::array<int, 3>> offsets_;
  std::vector<int64_t> linear_;  // the offsets as linear index steps
  int bits_ = 0;                         // b when packed, else 0
  uint32_t mask_ = 0;                    // 2^b − 1
  bool wide_ = false;
  std::vector<uint16_t> packed_counts_;  // n words, count k in bits [k·b, (k+1)·b), when packed
  std::vector<uint8_t> narrow_counts_;   // n × L, when neither packed nor wide_
  std::vector<uint16_t> wide_counts_;    // n × L, when wide_
};

}  // namespace hewmesh::segment
