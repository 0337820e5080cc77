#include <hewmesh/error.h>
#include <hewmesh/segment/ring_counts.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <utility>

#include "../core/parallel.h"

namespace hewmesh::segment {

std::vector<std::array<int, 3>> ring_offsets(int omega) {
  if (omega < 1 || omega > 10) fail(ErrorKind::InvalidInput, "omega must be in [1, 10], got " + std::to_string(omega));
  std::vector<std::array<int, 3>> d;
  for (int z = -omega; z <= omega; ++z)
    for (int y = -omega; y <= omega; ++y)
      for (int x = -omega; x <= omega; ++x)
        if ((x || y || z) && x * x + y * y + z * z <= omega * omega) d.push_back({x, y, z});
  return d;
}

RingCounts::RingCounts(const Grid& grid, ClusterFlags inside, int classes, int omega, int threads)
    : grid_(grid), inside_(inside), classes_(classes), omega_(omega), threads_(core::detail::resolve_threads(threads)),
      offsets_(ring_offsets(omega)) {
  for (const auto& d : offsets_) linear_.push_back(d[0] + grid.dims[0] * (d[1] + grid.dims[1] * d[2]));
  HEWMESH_ASSERT(inside.covers(static_cast<std::size_t>(grid.voxel_count())), "inside flags do not match the grid");
  HEWMESH_ASSERT(classes >= 1 && classes <= 255, "class count out of range");
  const auto n = static_cast<std::size_t>(grid.voxel_count());
  const std::size_t size = n * static_cast<std::size_t>(classes);
  const int b = static_cast<int>(std::bit_width(offsets_.size()));  // bits for a count in [0, ring size]
  if (classes * b <= 16) {
    bits_ = b;
    mask_ = (uint32_t{1} << b) - 1;
    packed_counts_.assign(n, 0);
    return;
  }
  wide_ = offsets_.size() > 255;
  if (wide_)
    wide_counts_.assign(size, 0);
  else
    narrow_counts_.assign(size, 0);
}

std::vector<uint16_t> RingCounts::valid_counts() const {
  std::vector<uint16_t> v(static_cast<std::size_t>(grid_.voxel_count()));
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<uint16_t>(valid(static_cast<int64_t>(i)));
  return v;
}

std::vector<uint16_t> RingCounts::counts() const {
  if (bits_) {
    const auto n = static_cast<std::size_t>(grid_.voxel_count());
    std::vector<uint16_t> c(n * static_cast<std::size_t>(classes_));
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < classes_; ++k)
        c[i * static_cast<std::size_t>(classes_) + static_cast<std::size_t>(k)] = static_cast<uint16_t>(count(static_cast<int64_t>(i), k));
    return c;
  }
  if (wide_) return wide_counts_;
  return std::vector<uint16_t>(narrow_counts_.begin(), narrow_counts_.end());
}

// Calls f(j) for every in-region ring neighbour j of voxel i whose z lies in [zlo, zhi).
template <class F>
void RingCounts::for_each_ring_neighbour(int64_t i, int64_t zlo, int64_t zhi, F&& f) const {
  const int64_t nx = grid_.dims[0], ny = grid_.dims[1];
  const int64_t x = i % nx, y = (i / nx) % ny, z = i / (nx * ny);
  const int64_t w = omega_;
  if (x >= w && y >= w && x + w < nx && y + w < ny && z - w >= zlo && z + w < zhi) {
    // Interior: every ring neighbour exists and lies in the slab; no bounds checks.
    for (const int64_t d : linear_) {
      const int64_t j = i + d;
      if (inside_[static_cast<std::size_t>(j)]) f(j);
    }
    return;
  }
  for (const auto& d : offsets_) {
    const int64_t xx = x + d[0], yy = y + d[1], zz = z + d[2];
    if (zz < zlo || zz >= zhi || xx < 0 || yy < 0 || xx >= nx || yy >= ny) continue;
    const int64_t j = xx + nx * (yy + ny * zz);
    if (inside_[static_cast<std::size_t>(j)]) f(j);
  }
}

void RingCounts::recount(std::span<const uint8_t> labels) {
  if (bits_) {
    // Each field stays below 2^b (a count is at most the ring size), so the adds never carry.
    const int64_t nz = grid_.dims[2], slice = grid_.dims[0] * grid_.dims[1];
    core::detail::parallel_ranges(nz, threads_, [&](int64_t z0, int64_t z1, int) {
      for (int64_t i = z0 * slice; i < z1 * slice; ++i) {
        uint32_t w = 0;
        if (inside_[static_cast<std::size_t>(i)])
          for_each_ring_neighbour(i, 0, nz, [&](int64_t j) { w += uint32_t{1} << (labels[static_cast<std::size_t>(j)] * bits_); });
        packed_counts_[static_cast<std::size_t>(i)] = static_cast<uint16_t>(w);
      }
    });
    return;
  }
  if (wide_)
    recount_into(wide_counts_, labels);
  else
    recount_into(narrow_counts_, labels);
}

template <class T>
void RingCounts::recount_into(std::vector<T>& counts, std::span<const uint8_t> labels) {
  const int64_t nz = grid_.dims[2], slice = grid_.dims[0] * grid_.dims[1];
  const std::size_t L = static_cast<std::size_t>(classes_);
  core::detail::parallel_ranges(nz, threads_, [&](int64_t z0, int64_t z1, int) {
    for (int64_t i = z0 * slice; i < z1 * slice; ++i) {
      T* c = counts.data() + static_cast<std::size_t>(i) * L;
      std::fill(c, c + L, T{0});
      if (!inside_[static_cast<std::size_t>(i)]) continue;
      for_each_ring_neighbour(i, 0, nz, [&](int64_t j) { ++c[labels[static_cast<std::size_t>(j)]]; });
    }
  });
}

void RingCounts::apply_changes(std::span<const int64_t> changed, std::span<const uint8_t> old_labels,
                               std::span<const uint8_t> new_labels) {
  if (changed.empty()) return;
  // The listed voxels with linear index in [a, b), ascending.
  auto listed = [&](int64_t a, int64_t b, auto&& f) {
    auto first = std::lower_bound(changed.begin(), changed.end(), a);
    auto last = std::lower_bound(changed.begin(), changed.end(), b);
    for (auto it = first; it != last; ++it) f(*it);
  };
  apply_changes_with(listed, [&](int64_t i) { return std::pair<std::size_t, std::size_t>(old_labels[std::size_t(i)], new_labels[std::size_t(i)]); });
}

void RingCounts::apply_changes(std::span<const uint8_t> old_labels, std::span<const uint8_t> new_labels) {
  // The clustered voxels with linear index in [a, b) whose label differs, ascending; runs of equal labels
  // are skipped with std::mismatch.
  auto differing = [&](int64_t a, int64_t b, auto&& f) {
    const uint8_t* o = old_labels.data();
    const uint8_t* l = new_labels.data();
    const uint8_t* end = o + b;
    for (const uint8_t* p = o + a; p != end; ++p) {
      p = std::mismatch(p, end, l + (p - o)).first;
      if (p == end) break;
      const int64_t i = p - o;
      if (inside_[static_cast<std::size_t>(i)]) f(i);
    }
  };
  apply_changes_with(differing, [&](int64_t i) { return std::pair<std::size_t, std::size_t>(old_labels[std::size_t(i)], new_labels[std::size_t(i)]); });
}

void RingCounts::apply_marked_changes(std::span<uint8_t> labels) {
  // The marked voxels (a label ≥ 16) with linear index in [a, b), ascending; eight labels are tested at
  // a time for a high-nibble bit.
  auto marked = [&](int64_t a, int64_t b, auto&& f) {
    const uint8_t* l = labels.data();
    int64_t i = a;
    for (; i + 8 <= b; i += 8) {
      uint64_t w;
      std::memcpy(&w, l + i, 8);
      if (!(w & 0xF0F0F0F0F0F0F0F0ull)) continue;
      for (int64_t j = i; j < i + 8; ++j)
        if (l[j] >= 16) f(j);
    }
    for (; i < b; ++i)
      if (l[i] >= 16) f(i);
  };
  apply_changes_with(marked, [&](int64_t i) {
    const uint8_t v = labels[std::size_t(i)];
    return std::pair<std::size_t, std::size_t>((v >> 4) - 1, v & 15);
  });
  clear_label_marks(labels, threads_);
}

void clear_label_marks(std::span<uint8_t> labels, int threads) {
  core::detail::parallel_ranges(static_cast<int64_t>(labels.size()), core::detail::resolve_threads(threads),
                                [&](int64_t a, int64_t b, int) {
                                  for (int64_t i = a; i < b; ++i) labels[std::size_t(i)] &= 15;
                                });
}

template <class Visit, class Pair>
void RingCounts::apply_changes_with(Visit&& visit_changed, Pair&& pair_of) {
  const std::size_t L = static_cast<std::size_t>(classes_);
  if (bits_) {
    // Field o is at least 1 where it is decremented (the changed voxel was counted there), so the word
    // arithmetic never borrows nor carries across fields.
    apply_changes_to(visit_changed, pair_of, [&](int64_t j, std::size_t o, std::size_t l) {
      uint16_t& w = packed_counts_[static_cast<std::size_t>(j)];
      w = static_cast<uint16_t>(w - (1u << (o * unsigned(bits_))) + (1u << (l * unsigned(bits_))));
    });
  } else if (wide_) {
    apply_changes_to(visit_changed, pair_of, [&](int64_t j, std::size_t o, std::size_t l) {
      uint16_t* c = wide_counts_.data() + static_cast<std::size_t>(j) * L;
      --c[o];
      ++c[l];
    });
  } else {
    apply_changes_to(visit_changed, pair_of, [&](int64_t j, std::size_t o, std::size_t l) {
      uint8_t* c = narrow_counts_.data() + static_cast<std::size_t>(j) * L;
      --c[o];
      ++c[l];
    });
  }
}

template <class Visit, class Pair, class Update>
void RingCounts::apply_changes_to(Visit&& visit_changed, Pair&& pair_of, Update&& update) {
  const int64_t nz = grid_.dims[2], slice = grid_.dims[0] * grid_.dims[1];
  // Each thread updates the targets in its own z-slab; a changed voxel affects targets within ω slices.
  core::detail::parallel_ranges(nz, threads_, [&](int64_t z0, int64_t z1, int) {
    const int64_t a = std::max<int64_t>(0, z0 - omega_) * slice, b = std::min<int64_t>(nz, z1 + omega_) * slice;
    visit_changed(a, b, [&](int64_t i) {
      const auto [o, l] = pair_of(i);
      if (o == l) return;
      for_each_ring_neighbour(i, z0, z1, [&](int64_t j) { update(j, o, l); });
    });
  });
}

}  // namespace hewmesh::segment
