// VoxelOctree: the 2:1 balanced octree of a voxel grid that dual_contour_tet_adaptive meshes. Level k has
// blocks of 2^k voxels a side (block b spans voxels 2^k·b .. 2^k·(b + 1) − 1); each block is absent
// (inside a coarser leaf), a leaf, or refined (its children are present). Built in three steps:
//   1. classes: a block's class is its voxels' common class, or kMixedClass when they differ (blocks
//      reaching beyond the grid count the missing voxels as kUnmeshedClass); a block of one class c no
//      larger than 2^level_cap(c) is a leaf, and single voxels always are;
//   2. 2:1 balance across faces, edges and corners: no leaf has a neighbour (26-neighbourhood) more than
//      one level finer;
//   3. a meshed leaf (class neither kMixedClass nor kUnmeshedClass) whose six face neighbours are all
//      refined is split and the tree rebalanced, up to 4 passes (such a leaf would be coned over many
//      small triangles, while its children are about as many tets and better shaped).
// Then the voxel corners that are a corner of some leaf are marked (corner_used).
//
//   dims          the grid's voxels per axis (all ≥ 1)
//   voxel_class   per voxel, index x + dims[0]·(y + dims[1]·z): its class (a material, kUnmeshedClass, or
//                 kMixedClass for a voxel that must stay a leaf of its own)
//   max_level     the coarsest leaf: 2^max_level voxels a side
//   class_max_level  optional per-class caps, indexed by class 0..65535 (a material's label): a block of
//                 class c is a leaf only up to 2^min(max_level, class_max_level[c]) voxels a side; classes
//                 past its end (kUnmeshedClass among them) are capped by max_level alone. Balance and
//                 step 3 only split, so every leaf of class c ends at most that coarse.
// Private to engine/mesh.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace hewmesh::mesh::detail {

using Vec3i = std::array<int64_t, 3>;

inline constexpr uint32_t kUnmeshedClass = 65537;    // nothing to mesh (background unless meshed, outside)
inline constexpr uint32_t kMixedClass = 0xFFFFFFFFu;  // several classes in the block (or a voxel kept alone)

class VoxelOctree {
 public:
  VoxelOctree(const Vec3i& dims, std::vector<uint32_t> voxel_class, int max_level,
              const std::vector<int8_t>& class_max_level = {});

  int top() const { return K_; }  // the coarsest level (one block)
  const Vec3i& dims(int k) const { return dims_[static_cast<std::size_t>(k)]; }
  bool in(int k, const Vec3i& b) const {
    const auto& d = dims(k);
    return b[0] >= 0 && b[1] >= 0 && b[2] >= 0 && b[0] < d[0] && b[1] < d[1] && b[2] < d[2];
  }
  bool leaf(int k, const Vec3i& b) const { return state(k, b) == kLeaf; }
  bool refined(int k, const Vec3i& b) const { return state(k, b) == kRefined; }
  uint32_t leaf_class(int k, const Vec3i& b) const { return class_[offset_[static_cast<std::size_t>(k)] + at(k, b)]; }
  // Whether voxel corner c (0..dims(0) a side) is a corner of some leaf.
  bool corner_used(const Vec3i& c) const;

 private:
  enum : uint8_t { kAbsent = 0, kLeaf = 1, kRefined = 2 };
  std::size_t at(int k, const Vec3i& b) const {
    const auto& d = dims(k);
    return static_cast<std::size_t>(b[0] + d[0] * (b[1] + d[1] * b[2]));
  }
  uint8_t state(int k, const Vec3i& b) const { return state_[static_cast<std::size_t>(k)][at(k, b)]; }
  uint8_t& state(int k, const Vec3i& b) { return state_[static_cast<std::size_t>(k)][at(k, b)]; }
  static Vec3i up(const Vec3i& b, int by) { return {b[0] >> by, b[1] >> by, b[2] >> by}; }
  void split(int k, const Vec3i& b);

  void classify(std::vector<uint32_t> voxel_class);
  void choose_leaves(int max_level, const std::vector<int8_t>& class_max_level);
  void balance();
  void split_surrounded_leaves();
  void mark_corners();

  int K_ = 0;
  std::vector<Vec3i> dims_;
  std::vector<uint32_t> class_;      // every level's blocks' classes, concatenated
  std::vector<std::size_t> offset_;  // level k's blocks start at class_[offset_[k]]
  std::vector<std::vector<uint8_t>> state_;
  std::vector<uint8_t> corner_;  // per voxel corner: a corner of some leaf
};

}  // namespace hewmesh::mesh::detail
