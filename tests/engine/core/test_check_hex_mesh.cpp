#include "hex_shapes.h"

#include <hewmesh/core/check_hex_mesh.h>

#include <catch2/catch.hpp>
#include <limits>

using namespace hewmesh;

namespace {

// nx × 1 × 1 row of unit cubes sharing faces, one material per cube from `mats`.
HexMesh row(const std::vector<uint16_t>& mats) {
  HexMesh m;
  const int n = static_cast<int>(mats.size());
  for (int x = 0; x <= n; ++x)
    for (int z = 0; z < 2; ++z)
      for (int y = 0; y < 2; ++y) m.vertices.emplace_back(x, y, z);
  auto id = [](int x, int y, int z) { return static_cast<int32_t>(4 * x + 2 * z + y); };
  for (int x = 0; x < n; ++x)
    m.hexes.push_back({id(x, 0, 0), id(x + 1, 0, 0), id(x + 1, 1, 0), id(x, 1, 0), id(x, 0, 1), id(x + 1, 0, 1),
                       id(x + 1, 1, 1), id(x, 1, 1)});
  m.materials = mats;
  return m;
}

}  // namespace

TEST_CASE("a row of cubes of two materials is a valid hex mesh with closed material surfaces", "[check_hex_mesh]") {
  const auto r = core::check_hex_mesh(row({1, 1, 2}));
  CHECK(r.ok());
  CHECK(r.summary().empty());
  CHECK(r.boundary_faces == 14);
  CHECK(r.interface_faces == 1);
  CHECK(r.materials == 2);
  CHECK(r.doublets == 3);  // every cube of a row has several faces on its material's boundary
}

TEST_CASE("an inverted hex, a repeated index and a duplicate vertex are each reported", "[check_hex_mesh]") {
  HexMesh m = row({1, 1});
  std::swap_ranges(m.hexes[1].begin(), m.hexes[1].begin() + 4, m.hexes[1].begin() + 4);
  auto r = core::check_hex_mesh(m);
  CHECK(r.non_positive_hexes == 1);
  CHECK(r.misoriented_faces == 1);
  CHECK_FALSE(r.ok());

  m = row({1});
  m.hexes[0][7] = m.hexes[0][0];
  CHECK(core::check_hex_mesh(m).bad_hexes == 1);

  m = row({1});
  m.vertices.push_back(m.vertices[0]);
  m.hexes[0][0] = 8;
  r = core::check_hex_mesh(m);
  CHECK(r.duplicate_vertices == 1);
  CHECK(r.unused_vertices == 1);
}

TEST_CASE("a face used by three hexes is overshared", "[check_hex_mesh]") {
  HexMesh m = row({1, 2});
  // A third hex on the far side of the shared face x = 1 (vertices 4..7), overlapping the second.
  const int32_t b = static_cast<int32_t>(m.vertices.size());
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 2; ++y) m.vertices.emplace_back(1.5, y, z);
  m.hexes.push_back({4, b, b + 1, 5, 6, b + 2, b + 3, 7});
  m.materials.push_back(3);
  const auto r = core::check_hex_mesh(m);
  CHECK(r.non_positive_hexes == 0);
  CHECK(r.overshared_faces == 3);
  CHECK_FALSE(r.ok());
}

TEST_CASE("two cubes of one material meeting only along an edge give a non-manifold edge", "[check_hex_mesh]") {
  HexMesh m;
  for (const auto& p : test::unit_cube()) m.vertices.push_back(p);
  m.hexes.push_back({0, 1, 2, 3, 4, 5, 6, 7});
  // Second cube at (1,1,0)–(2,2,1) shares the edge 2–6.
  const std::array<Eigen::Vector3d, 6> extra{Eigen::Vector3d(2, 1, 0), Eigen::Vector3d(2, 2, 0), Eigen::Vector3d(1, 2, 0),
                                            Eigen::Vector3d(2, 1, 1), Eigen::Vector3d(2, 2, 1), Eigen::Vector3d(1, 2, 1)};
  for (const auto& p : extra) m.vertices.push_back(p);
  m.hexes.push_back({2, 8, 9, 10, 6, 11, 12, 13});
  m.materials = {3, 3};
  const auto r = core::check_hex_mesh(m);
  CHECK(r.non_manifold_edges == 1);
  CHECK_FALSE(r.ok());
}

TEST_CASE("two cubes of one material meeting only at a corner give a non-manifold vertex", "[check_hex_mesh]") {
  HexMesh m;
  for (const auto& p : test::unit_cube()) m.vertices.push_back(p);
  m.hexes.push_back({0, 1, 2, 3, 4, 5, 6, 7});
  // A second unit cube from (1,1,1): its corner 0 is the first cube's corner 6.
  std::array<int32_t, 8> h{};
  h[0] = 6;
  const auto c = test::unit_cube();
  for (std::size_t k = 1; k < 8; ++k) {
    m.vertices.push_back(c[k] + Eigen::Vector3d(1, 1, 1));
    h[k] = static_cast<int32_t>(m.vertices.size()) - 1;
  }
  m.hexes.push_back(h);
  m.materials = {2, 2};
  auto r = core::check_hex_mesh(m);
  INFO(r.summary());
  CHECK(r.non_positive_hexes == 0);
  CHECK(r.non_manifold_vertices == 1);
  CHECK(r.non_manifold_edges == 0);
  CHECK_FALSE(r.ok());
  m.materials = {2, 3};
  CHECK(core::check_hex_mesh(m).ok());
}

TEST_CASE("out-of-range indices, a short material array and a NaN coordinate are reported", "[check_hex_mesh]") {
  HexMesh m = row({1, 1});
  m.hexes[1][5] = 99;
  CHECK(core::check_hex_mesh(m).bad_hexes == 1);
  m = row({1, 1});
  m.materials.pop_back();
  CHECK(core::check_hex_mesh(m).bad_hexes == 1);
  m = row({1, 2});
  m.vertices[5].x() = std::numeric_limits<double>::quiet_NaN();
  core::HexMeshCheckParams p;
  p.surface_intersections = true;
  const auto r = core::check_hex_mesh(m, p);
  CHECK(r.non_finite_vertices == 1);
  CHECK(r.duplicate_vertices == 0);
  CHECK_FALSE(r.ok());
}

TEST_CASE("overlapping cubes of two materials are caught by the surface-intersection check", "[check_hex_mesh]") {
  HexMesh m = row({1});
  const int32_t b = static_cast<int32_t>(m.vertices.size());
  for (int k = 0; k < 8; ++k) m.vertices.push_back(m.vertices[static_cast<std::size_t>(k)] + Eigen::Vector3d(0.5, 0.3, 0.2));
  std::array<int32_t, 8> h = m.hexes[0];
  for (auto& v : h) v += b;
  m.hexes.push_back(h);
  m.materials.push_back(2);
  CHECK(core::check_hex_mesh(m).ok());  // off by default: every topological check passes
  core::HexMeshCheckParams p;
  p.surface_intersections = true;
  const auto r = core::check_hex_mesh(m, p);
  CHECK(r.intersecting_faces > 0);
  CHECK_FALSE(r.ok());
  CHECK(core::check_hex_mesh(row({1, 2, 2}), p).ok());  // interface quads are tested once, not against themselves
}
