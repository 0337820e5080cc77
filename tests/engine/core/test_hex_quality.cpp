#include "hex_shapes.h"

#include <hewmesh/core/hex_quality.h>

#include <Eigen/LU>
#include <catch2/catch.hpp>
#include <cmath>

using namespace hewmesh;

TEST_CASE("a unit cube has scaled Jacobian 1 and condition number 1 at every corner", "[hex_quality]") {
  auto x = test::unit_cube();
  for (auto& p : x) p = 2.5 * p + Eigen::Vector3d(1, -2, 3);  // similarity invariant
  for (int c = 0; c < 8; ++c) {
    CHECK(core::corner_scaled_jacobian(x, c) == Approx(1.0));
    CHECK(core::corner_condition(x, c) == Approx(1.0));
    CHECK(core::corner_jacobian(x, c).determinant() == Approx(2.5 * 2.5 * 2.5));
  }
  CHECK(core::hex_volume(x) == Approx(2.5 * 2.5 * 2.5));
}

TEST_CASE("a hex sheared by half its height has scaled Jacobian 2/sqrt(5) and condition 13/12", "[hex_quality]") {
  auto x = test::unit_cube();
  for (int i = 4; i < 8; ++i) x[static_cast<std::size_t>(i)][0] += 0.5;
  // Every corner: two unit edges and one edge (±0.5, 0, ±1); det 1; ‖J‖² = ‖J⁻¹‖² = 3.25.
  CHECK(core::hex_scaled_jacobian(x) == Approx(2.0 / std::sqrt(5.0)));
  CHECK(core::hex_condition(x) == Approx(13.0 / 12.0));
  CHECK(core::hex_volume(x) == Approx(1.0));
}

TEST_CASE("a flat box keeps scaled Jacobian 1 while its condition number grows like 1/height", "[hex_quality]") {
  auto x = test::unit_cube();
  const double e = 0.01;
  for (int i = 4; i < 8; ++i) x[static_cast<std::size_t>(i)][2] = e;
  CHECK(core::hex_scaled_jacobian(x) == Approx(1.0));
  CHECK(core::hex_condition(x) == Approx(std::sqrt(2 + e * e) * std::sqrt(2 + 1 / (e * e)) / 3.0));
  CHECK(core::hex_volume(x) == Approx(e));
}

TEST_CASE("a hex whose corner is pushed to near the plane of its neighbours is near degenerate", "[hex_quality]") {
  auto x = test::unit_cube();
  // Vertex 6 at t(1,1,1): with s = 1 − t its edges are (s,−t,s), (−t,s,s), (s,s,−t); det = t³ − 3s²t − 2s³,
  // which is 0 at t = 2/3 (vertex 6 in the plane of 2, 5, 7); each edge has length sqrt(2s² + t²).
  const double t = 2.0 / 3.0 + 0.01, s = 1 - t;
  x[6] = Eigen::Vector3d(t, t, t);
  const double det = t * t * t - 3 * s * s * t - 2 * s * s * s, len = std::sqrt(2 * s * s + t * t);
  CHECK(core::corner_scaled_jacobian(x, 6) == Approx(det / (len * len * len)));
  CHECK(core::hex_scaled_jacobian(x) == Approx(det / (len * len * len)));
  CHECK(core::hex_scaled_jacobian(x) < 0.06);
  const Eigen::Matrix3d J = core::corner_jacobian(x, 6);
  CHECK(core::corner_condition(x, 6) == Approx(J.norm() * J.inverse().norm() / 3.0));
  CHECK(core::hex_condition(x) > 10);
  x[6] = Eigen::Vector3d(0.5, 0.5, 0.5);  // past the plane: inverted corner
  CHECK(core::corner_scaled_jacobian(x, 6) < 0);
  CHECK(std::isinf(core::hex_condition(x)));
}

TEST_CASE("mesh quality counts inverted hexes and sums material volumes", "[hex_quality]") {
  HexMesh m;
  for (const auto& p : test::unit_cube()) m.vertices.push_back(p);
  for (const auto& p : test::unit_cube()) m.vertices.push_back(p + Eigen::Vector3d(2, 0, 0));
  m.hexes.push_back({0, 1, 2, 3, 4, 5, 6, 7});
  m.hexes.push_back({12, 13, 14, 15, 8, 9, 10, 11});  // top and bottom swapped: inverted
  m.materials = {1, 2};
  const auto r = core::measure_hex_quality(m);
  CHECK(r.elements == 2);
  CHECK(r.inverted == 1);
  CHECK(r.scaled_jacobian_min == Approx(-1.0));
  CHECK(std::isinf(r.condition_max));
  REQUIRE(r.materials.size() == 2);
  CHECK(r.materials[0].volume == Approx(1.0));
  CHECK(r.materials[1].volume == Approx(-1.0));
  CHECK(r.scaled_jacobian_histogram[0] == 1);
  CHECK(r.scaled_jacobian_histogram[9] == 1);
}
