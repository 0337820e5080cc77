// The voxel octree under per-class level caps (engine/mesh/voxel_octree.h, internal): every leaf is no
// coarser than its class's cap, leaves are single-class, and the tree stays 2:1 balanced across faces,
// edges and corners, so the sizes grade by a factor of 2 per leaf at most.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <random>

#include "../../../engine/mesh/voxel_octree.h"

using hewmesh::mesh::detail::kMixedClass;
using hewmesh::mesh::detail::Vec3i;
using hewmesh::mesh::detail::VoxelOctree;

namespace {

// Per voxel of the grid, the level of the leaf that holds it (-1: none; a voxel is in exactly one).
std::vector<int> leaf_levels(const VoxelOctree& o, const std::vector<uint32_t>& cls, const std::vector<int8_t>& caps, int max_level) {
  const Vec3i P = o.dims(0);
  std::vector<int> level(static_cast<std::size_t>(P[0] * P[1] * P[2]), -1);
  for (int k = 0; k <= o.top(); ++k) {
    const auto d = o.dims(k);
    const int64_t s = int64_t{1} << k;
    for (int64_t z = 0; z < d[2]; ++z)
      for (int64_t y = 0; y < d[1]; ++y)
        for (int64_t x = 0; x < d[0]; ++x) {
          if (!o.leaf(k, {x, y, z})) continue;
          const uint32_t c = o.leaf_class(k, {x, y, z});
          if (k > 0) {
            REQUIRE(c != kMixedClass);
            const int cap = c < caps.size() ? std::min<int>(max_level, caps[c]) : max_level;
            INFO("leaf of class " << c << " at level " << k << ", cap " << cap);
            REQUIRE(k <= cap);
          }
          for (int64_t vz = z * s; vz < std::min((z + 1) * s, P[2]); ++vz)
            for (int64_t vy = y * s; vy < std::min((y + 1) * s, P[1]); ++vy)
              for (int64_t vx = x * s; vx < std::min((x + 1) * s, P[0]); ++vx) {
                const auto i = static_cast<std::size_t>(vx + P[0] * (vy + P[1] * vz));
                REQUIRE(level[i] == -1);
                level[i] = k;
                if (k > 0) REQUIRE(cls[i] == c);
              }
        }
  }
  return level;
}

}  // namespace

TEST_CASE("voxel octree: class caps bound every leaf and the tree stays 2:1 balanced", "[voxel_octree]") {
  std::mt19937 rng(3);
  const Vec3i P{45, 41, 43};
  // Nested boxes of classes 1..3 with a few random voxels of class 4 (single-voxel features) in the outer one.
  std::vector<uint32_t> cls(static_cast<std::size_t>(P[0] * P[1] * P[2]));
  std::uniform_int_distribution<int> U(0, 999);
  for (int64_t z = 0; z < P[2]; ++z)
    for (int64_t y = 0; y < P[1]; ++y)
      for (int64_t x = 0; x < P[0]; ++x) {
        const int64_t d = std::min({x, y, z, P[0] - 1 - x, P[1] - 1 - y, P[2] - 1 - z});
        cls[static_cast<std::size_t>(x + P[0] * (y + P[1] * z))] = d >= 10 ? 3u : d >= 5 ? 2u : U(rng) < 3 ? 4u : 1u;
      }
  std::vector<int8_t> caps(65536, 4);
  caps[1] = 1;
  caps[3] = 0;
  for (const auto& [c, max_level] : std::vector<std::pair<std::vector<int8_t>, int>>{{{}, 5}, {caps, 5}, {caps, 2}}) {
    const VoxelOctree o(P, cls, max_level, c);
    const auto level = leaf_levels(o, cls, c, max_level);
    int coarsest3 = -1, coarsest2 = -1;
    for (int64_t z = 0; z < P[2]; ++z)
      for (int64_t y = 0; y < P[1]; ++y)
        for (int64_t x = 0; x < P[0]; ++x) {
          const auto i = static_cast<std::size_t>(x + P[0] * (y + P[1] * z));
          REQUIRE(level[i] >= 0);
          if (cls[i] == 3) coarsest3 = std::max(coarsest3, level[i]);
          if (cls[i] == 2) coarsest2 = std::max(coarsest2, level[i]);
          // 2:1: leaves that touch (26-neighbour voxels) differ by one level at most.
          for (int dz = -1; dz <= 1; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                const int64_t X = x + dx, Y = y + dy, Z = z + dz;
                if (X < 0 || Y < 0 || Z < 0 || X >= P[0] || Y >= P[1] || Z >= P[2]) continue;
                REQUIRE(std::abs(level[i] - level[static_cast<std::size_t>(X + P[0] * (Y + P[1] * Z))]) <= 1);
              }
        }
    if (c.empty()) {
      CHECK(coarsest3 >= 2);  // uncapped, the inner box has coarse leaves
    } else {
      CHECK(coarsest3 == 0);
      CHECK(coarsest2 >= 1);
    }
  }
}
