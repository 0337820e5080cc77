#include "voxel_octree.h"

#include <algorithm>
#include <utility>

namespace hewmesh::mesh::detail {
namespace {

// Child ch (bit 0: x, 1: y, 2: z) of block (x, y, z) one level down.
Vec3i child(int64_t x, int64_t y, int64_t z, int ch) { return {2 * x + (ch & 1), 2 * y + ((ch >> 1) & 1), 2 * z + ((ch >> 2) & 1)}; }

// f(b) for every block of a level with dims d, z slowest.
template <class F>
void for_blocks(const Vec3i& d, F&& f) {
  for (int64_t z = 0; z < d[2]; ++z)
    for (int64_t y = 0; y < d[1]; ++y)
      for (int64_t x = 0; x < d[0]; ++x) f(Vec3i{x, y, z});
}

}  // namespace

VoxelOctree::VoxelOctree(const Vec3i& dims, std::vector<uint32_t> voxel_class, int max_level,
                         const std::vector<int8_t>& class_max_level) {
  Vec3i d = dims;
  dims_.push_back(d);
  while (d[0] > 1 || d[1] > 1 || d[2] > 1) {
    d = {(d[0] + 1) / 2, (d[1] + 1) / 2, (d[2] + 1) / 2};
    dims_.push_back(d);
  }
  K_ = static_cast<int>(dims_.size()) - 1;
  classify(std::move(voxel_class));
  choose_leaves(max_level, class_max_level);
  balance();
  split_surrounded_leaves();
  mark_corners();
}

void VoxelOctree::split(int k, const Vec3i& b) {
  state(k, b) = kRefined;
  for (int c = 0; c < 8; ++c) {
    const Vec3i ch = child(b[0], b[1], b[2], c);
    if (in(k - 1, ch)) state(k - 1, ch) = kLeaf;
  }
}

// Step 1: a block is one class if its eight children are (children beyond the grid are unmeshed).
void VoxelOctree::classify(std::vector<uint32_t> voxel_class) {
  offset_.assign(dims_.size() + 1, 0);
  for (std::size_t k = 0; k < dims_.size(); ++k)
    offset_[k + 1] = offset_[k] + static_cast<std::size_t>(dims_[k][0] * dims_[k][1] * dims_[k][2]);
  class_ = std::move(voxel_class);
  class_.resize(offset_.back(), kMixedClass);
  for (int k = 1; k <= K_; ++k)
    for_blocks(dims(k), [&](const Vec3i& b) {
      uint32_t c = 0;
      bool first = true;
      for (int ch = 0; ch < 8 && c != kMixedClass; ++ch) {
        const Vec3i cb = child(b[0], b[1], b[2], ch);
        const uint32_t cc = in(k - 1, cb) ? leaf_class(k - 1, cb) : kUnmeshedClass;
        c = first ? cc : (cc == c ? c : kMixedClass);
        first = false;
      }
      class_[offset_[static_cast<std::size_t>(k)] + at(k, b)] = c;
    });
}

// Step 1, leaves: from the top down, a present block is a leaf if it can be (one class, no larger than
// its class's cap, or a voxel), else refined.
void VoxelOctree::choose_leaves(int max_level, const std::vector<int8_t>& class_max_level) {
  state_.resize(dims_.size());
  for (std::size_t k = 0; k < dims_.size(); ++k) state_[k].assign(offset_[k + 1] - offset_[k], kAbsent);
  const auto cap = [&](uint32_t c) {
    return c < class_max_level.size() ? std::min(max_level, static_cast<int>(class_max_level[c])) : max_level;
  };
  const auto leafable = [&](int k, const Vec3i& b) {
    if (k == 0) return true;
    const uint32_t c = leaf_class(k, b);
    return c != kMixedClass && k <= cap(c);
  };
  state(K_, {0, 0, 0}) = leafable(K_, {0, 0, 0}) ? kLeaf : kRefined;
  for (int k = K_; k >= 1; --k)
    for_blocks(dims(k), [&](const Vec3i& b) {
      if (state(k, b) != kRefined) return;
      for (int ch = 0; ch < 8; ++ch) {
        const Vec3i cb = child(b[0], b[1], b[2], ch);
        if (in(k - 1, cb)) state(k - 1, cb) = leafable(k - 1, cb) ? kLeaf : kRefined;
      }
    });
}

// Step 2: levels are visited finest first: every leaf of level j splits the coarser leaves among its 26
// neighbours down to level j + 1. Splitting only makes leaves finer, so a level once balanced stays
// balanced.
void VoxelOctree::balance() {
  for (int j = 0; j + 2 <= K_; ++j)
    for_blocks(dims(j), [&](const Vec3i& b) {
      if (state(j, b) != kLeaf) return;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const Vec3i n{b[0] + dx, b[1] + dy, b[2] + dz};
            if (!in(j, n)) continue;
            while (state(j + 1, up(n, 1)) == kAbsent) {
              int k = j + 2;
              while (state(k, up(n, k - j)) == kAbsent) ++k;
              split(k, up(n, k - j));
            }
          }
    });
}

// Step 3: a leaf refined all round is split (each pass can make more leaves qualify; 4 passes catch
// nearly all of what a full cascade would).
void VoxelOctree::split_surrounded_leaves() {
  constexpr int need = 6;
  bool changed = true;
  for (int pass = 0; changed && pass < 4; ++pass) {
    changed = false;
    for (int k = 1; k <= K_; ++k)
      for_blocks(dims(k), [&](const Vec3i& b) {
        if (state(k, b) != kLeaf) return;
        const uint32_t c = leaf_class(k, b);
        if (c == kMixedClass || c == kUnmeshedClass) return;
        int refined_faces = 0;
        for (int a = 0; a < 3; ++a)
          for (int side = -1; side <= 1; side += 2) {
            Vec3i nb = b;
            nb[static_cast<std::size_t>(a)] += side;
            refined_faces += in(k, nb) && state(k, nb) == kRefined;
          }
        if (refined_faces < need) return;
        split(k, b);
        changed = true;
      });
    if (changed) balance();
  }
}

void VoxelOctree::mark_corners() {
  const Vec3i& P = dims(0);
  corner_.assign(static_cast<std::size_t>((P[0] + 1) * (P[1] + 1) * (P[2] + 1)), 0);
  for (int k = 0; k <= K_; ++k) {
    const int64_t s = int64_t{1} << k;
    for_blocks(dims(k), [&](const Vec3i& b) {
      if (state(k, b) != kLeaf) return;
      for (int c = 0; c < 8; ++c) {
        const Vec3i q{(b[0] + (c & 1)) * s, (b[1] + ((c >> 1) & 1)) * s, (b[2] + ((c >> 2) & 1)) * s};
        if (q[0] <= P[0] && q[1] <= P[1] && q[2] <= P[2])
          corner_[static_cast<std::size_t>(q[0] + (P[0] + 1) * (q[1] + (P[1] + 1) * q[2]))] = 1;
      }
    });
  }
}

bool VoxelOctree::corner_used(const Vec3i& k) const {
  const Vec3i& P = dims(0);
  for (int a = 0; a < 3; ++a)
    if (k[static_cast<std::size_t>(a)] < 0 || k[static_cast<std::size_t>(a)] > P[static_cast<std::size_t>(a)]) return false;
  return corner_[static_cast<std::size_t>(k[0] + (P[0] + 1) * (k[1] + (P[1] + 1) * k[2]))] != 0;
}

}  // namespace hewmesh::mesh::detail
