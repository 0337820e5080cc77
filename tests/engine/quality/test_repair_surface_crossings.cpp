// Surface crossings after quality improvement: two boundary sheets across a thin gap of background must not
// be pushed through each other (repair_surface_crossings.h, improve_tet_mesh.h).
#include <catch2/catch.hpp>
#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/core/surface_intersections.h>
#include <hewmesh/core/tet_quality.h>
#include <hewmesh/quality/improve_tet_mesh.h>
#include <hewmesh/quality/repair_surface_crossings.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <numeric>
#include <vector>

using namespace hewmesh;
using namespace hewmesh::quality;

namespace {

uint64_t splitmix64(uint64_t x) {
  uint64_t z = x + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Uniform in [−1, 1), a function of (seed, vertex, axis) only.
double jitter(uint64_t seed, uint64_t v, uint64_t axis) {
  return static_cast<double>(splitmix64(seed * 1000003 + 3 * v + axis) >> 11) * 0x1p-53 * 2 - 1;
}

// Two blocks of n_x × n × n unit cubes (6 Kuhn tets each, material 1), x ∈ [0, n_x] and [n_x + gap, 2 n_x + gap],
// so that their faces x = n_x and x = n_x + gap face each other across a gap of unmeshed background. Every
// vertex is jittered by up to `jit` per axis, except across the outer faces and the gap's faces (which stay
// planar, so the input is embedded); vertex (i, j, k) of plane i is index (i (n+1) + j)(n+1) + k.
TetMesh two_blocks_across_a_gap(double gap, double jit, uint64_t seed, int nx = 3, int n = 6) {
  TetMesh m;
  std::vector<double> xs;
  for (int i = 0; i <= nx; ++i) xs.push_back(i);
  for (int i = 0; i <= nx; ++i) xs.push_back(nx + gap + i);
  const int planes = static_cast<int>(xs.size());
  auto index = [&](int i, int j, int k) { return (i * (n + 1) + j) * (n + 1) + k; };
  for (int i = 0; i < planes; ++i)
    for (int j = 0; j <= n; ++j)
      for (int k = 0; k <= n; ++k) {
        const auto v = static_cast<uint64_t>(m.vertices.size());
        Eigen::Vector3d d(jitter(seed, v, 0), jitter(seed, v, 1), jitter(seed, v, 2));
        d *= jit;
        if (i == 0 || i == planes - 1 || i == nx || i == nx + 1) d.x() = 0;
        if (j == 0 || j == n) d.y() = 0;
        if (k == 0 || k == n) d.z() = 0;
        m.vertices.push_back(Eigen::Vector3d(xs[static_cast<std::size_t>(i)], j, k) + d);
      }
  for (int i = 0; i + 1 < planes; ++i) {
    if (i == nx) continue;  // the gap
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        std::array<int, 3> perm{0, 1, 2};
        do {  // the path 000 → e_a → e_a + e_b → 111 through the cube
          std::array<int, 3> c{0, 0, 0};
          std::array<int32_t, 4> t{index(i, j, k), 0, 0, 0};
          for (std::size_t s = 0; s < 3; ++s) {
            c[static_cast<std::size_t>(perm[s])] = 1;
            t[s + 1] = index(i + c[0], j + c[1], k + c[2]);
          }
          const auto p = [&](int q) { return m.vertices[static_cast<std::size_t>(t[static_cast<std::size_t>(q)])]; };
          if (core::signed_volume(p(0), p(1), p(2), p(3)) < 0) std::swap(t[2], t[3]);
          m.tets.push_back(t);
          m.materials.push_back(1);
        } while (std::next_permutation(perm.begin(), perm.end()));
      }
  }
  return m;
}

int64_t crossings(const TetMesh& m) { return static_cast<int64_t>(core::find_tet_surface_intersections(m).search.count()); }

}  // namespace

TEST_CASE("improving two jittered blocks across a 0.05 mm gap leaves their facing boundary sheets uncrossed",
          "[quality][improve][intersections]") {
  // The seed and jitter are one where the surface offsets (offset_surface_vertex.h) push vertices of the
  // face x = 3 through the face x = 3.05 (14 pairs without the repair).
  const TetMesh in = two_blocks_across_a_gap(0.05, 0.3, 2);
  REQUIRE(core::check_tet_mesh(in).ok());
  REQUIRE(crossings(in) == 0);
  ImproveTetMeshReport r;
  const TetMesh out = improve_tet_mesh(in, {}, &r);
  const auto check = core::check_tet_mesh(out);
  INFO(check.summary());
  CHECK(check.ok());
  CHECK(r.after.inverted == 0);
  CHECK(crossings(out) == 0);
  CHECK(r.crossings.left == 0);
  CHECK(r.crossings.found > 0);  // the operations did cross the sheets: the repair is what held them apart
  CHECK(r.after.joe_liu_min > r.before.joe_liu_min);

  SECTION("without the repair the operations cross the sheets (what the repair is for)") {
    ImproveTetMeshParams p;
    p.repair_crossings = false;
    const TetMesh crossed = improve_tet_mesh(in, p);
    CHECK(crossings(crossed) == r.crossings.found);
  }
}

TEST_CASE("a boundary vertex pushed across the gap is moved back until the sheets no longer cross, no tet inverted",
          "[quality][intersections]") {
  const TetMesh in = two_blocks_across_a_gap(0.05, 0.2, 1);
  REQUIRE(crossings(in) == 0);
  TetMesh m = in;
  // An inner vertex of the face x = 3 (plane 3) pushed 0.2 mm along +x, through the face x = 3.05.
  const int n = 6;
  const auto v = static_cast<std::size_t>((3 * (n + 1) + 3) * (n + 1) + 3);
  m.vertices[v].x() += 0.2;
  REQUIRE(crossings(m) > 0);
  REQUIRE(core::measure_tet_quality(m).inverted == 0);
  const RepairSurfaceCrossingsReport r = repair_surface_crossings(m, in.vertices);
  CHECK(r.found > 0);
  CHECK(r.left == 0);
  CHECK(crossings(m) == 0);
  CHECK(core::measure_tet_quality(m).inverted == 0);
  CHECK(m.vertices[v].x() < in.vertices[v].x() + 0.05);  // back on its side of the gap
  // Only that vertex moved.
  for (std::size_t u = 0; u < m.vertices.size(); ++u)
    if (u != v) CHECK(m.vertices[u] == in.vertices[u]);
  SECTION("a mesh whose surfaces do not cross is left as it is") {
    TetMesh same = in;
    const auto again = repair_surface_crossings(same, in.vertices);
    CHECK(again.found == 0);
    CHECK(same.vertices == in.vertices);
  }
}

namespace {

// Tets past the improver's rescue bounds (Joe–Liu 0.3, dihedral angles 20°–150°).
int64_t past_bounds(const TetMesh& m, const ImproveTetMeshParams& p) {
  int64_t n = 0;
  for (const auto& t : m.tets) {
    const auto& a = m.vertices[static_cast<std::size_t>(t[0])];
    const auto& b = m.vertices[static_cast<std::size_t>(t[1])];
    const auto& c = m.vertices[static_cast<std::size_t>(t[2])];
    const auto& d = m.vertices[static_cast<std::size_t>(t[3])];
    bool bad = core::joe_liu(a, b, c, d) < p.rescue_joe_liu;
    for (double angle : core::dihedral_angles(a, b, c, d))
      bad = bad || angle < p.rescue_min_dihedral || angle > p.rescue_max_dihedral;
    n += bad;
  }
  return n;
}

}  // namespace

TEST_CASE("the cleanup after the crossing repair clears tets the repair left past the bounds, without a new crossing",
          "[quality][improve][intersections]") {
  // Over seeds of 3 × 8 × 8 blocks across a 0.01 mm gap (the operations cross the sheets on most of them;
  // seeds whose jitter folds a cube are skipped): wherever the repair moved vertices, the report tells the
  // tets past the bounds after it and at the end as they are, the cleanup's result is kept only when it
  // has fewer, and the sheets stay apart. On a few seeds the repair leaves tets past the bounds (4 of the
  // 35 unfolded ones of these 60 when this was written); the cleanup must clear some (what it is for).
  const ImproveTetMeshParams p;
  int cleared = 0, repaired = 0, valid = 0;
  for (uint64_t seed = 1; seed <= 60; ++seed) {
    const TetMesh in = two_blocks_across_a_gap(0.01, 0.3, seed, 3, 8);
    if (!core::check_tet_mesh(in).ok() || crossings(in) > 0) continue;  // a jitter that folded a cube
    ++valid;
    ImproveTetMeshReport r;
    const TetMesh out = improve_tet_mesh(in, p, &r);
    INFO("seed " << seed << ": crossings found " << r.crossings.found << ", moved " << r.repair_moved_vertices
                 << ", past the bounds " << r.repair_short_tets << " -> " << r.repair_left_tets
                 << (r.repair_cleanup_kept ? " (kept)" : ""));
    const auto check = core::check_tet_mesh(out);
    INFO(check.summary());
    CHECK(check.ok());
    CHECK(crossings(out) == 0);
    CHECK(r.crossings.left == 0);
    if (r.crossings.found == 0) {
      CHECK(r.repair_moved_vertices == 0);
      continue;
    }
    ++repaired;
    CHECK(r.repair_moved_vertices > 0);
    CHECK(r.repair_left_tets <= r.repair_short_tets);
    CHECK(past_bounds(out, p) == r.repair_left_tets);
    if (r.repair_cleanup_kept) {
      cleared += r.repair_left_tets < r.repair_short_tets;
    } else {
      CHECK(r.repair_left_tets == r.repair_short_tets);
    }
  }
  INFO(valid << " valid inputs, " << repaired << " repaired, " << cleared << " cleared");
  CHECK(valid >= 30);
  CHECK(repaired >= valid / 2);
  CHECK(cleared > 0);
}
