// Tet quality measures against hand-computed values.
#include <hewmesh/core/tet_quality.h>

#include <catch2/catch.hpp>
#include <cmath>

using Eigen::Vector3d;
using namespace hewmesh;

namespace {
// Regular tet with edge sqrt(2): alternate corners of the unit cube, positively oriented.
const Vector3d A(0, 0, 0), B(1, 1, 0), C(0, 1, 1), D(1, 0, 1);
}  // namespace

TEST_CASE("regular tet has Joe-Liu quality 1 and all dihedral angles acos(1/3)", "[quality]") {
  CHECK(core::signed_volume(A, B, C, D) == Approx(1.0 / 3.0));
  CHECK(core::joe_liu(A, B, C, D) == Approx(1.0).epsilon(1e-12));
  for (double a : core::dihedral_angles(A, B, C, D)) CHECK(a == Approx(70.528779365509308));
}

TEST_CASE("inverted tet has negative volume and negative Joe-Liu quality", "[quality]") {
  CHECK(core::signed_volume(A, B, D, C) == Approx(-1.0 / 3.0));
  CHECK(core::joe_liu(A, B, D, C) == Approx(-1.0));
}

TEST_CASE("corner tet of a cube has dihedral angles of 90 and 54.7 degrees and hand-computed Joe-Liu", "[quality]") {
  const Vector3d o(0, 0, 0), x(1, 0, 0), y(0, 1, 0), z(0, 0, 1);
  auto ang = core::dihedral_angles(o, x, y, z);
  // Edges at the right-angled corner: 90°; edges of the slanted face: acos(1/sqrt(3)) = 54.7356°.
  CHECK(ang[0] == Approx(90));
  CHECK(ang[1] == Approx(90));
  CHECK(ang[2] == Approx(90));
  CHECK(ang[3] == Approx(54.735610317245346));
  CHECK(ang[4] == Approx(54.735610317245346));
  CHECK(ang[5] == Approx(54.735610317245346));
  // V = 1/6, Σe² = 3·1 + 3·2 = 9: Q3 = 8·3^2.5·(1/6)·9^-1.5 = 8·15.588457/6/27.
  CHECK(core::joe_liu(o, x, y, z) == Approx(8 * std::pow(3.0, 2.5) / 6.0 / 27.0));
}

TEST_CASE("flat tet has zero volume, zero Joe-Liu and a 180 degree dihedral", "[quality]") {
  const Vector3d a(0, 0, 0), b(2, 0, 0), c(0, 2, 0), d(1, 1, 0);
  CHECK(core::signed_volume(a, b, c, d) == Approx(0).margin(1e-15));
  CHECK(core::joe_liu(a, b, c, d) == Approx(0).margin(1e-15));
  auto ang = core::dihedral_angles(a, b, c, d);
  CHECK(*std::max_element(ang.begin(), ang.end()) == Approx(180).margin(1e-6));
}

TEST_CASE("mesh quality report counts inverted tets, per-material volume and histograms", "[quality]") {
  TetMesh m;
  m.vertices = {A, B, C, D, Vector3d(1, 1, 1)};
  m.tets = {{0, 1, 2, 3}, {1, 3, 2, 4}};
  m.materials = {1, 2};
  // Second tet: B, D, C, (1,1,1) — orientation as given is negative.
  const double v2 = core::signed_volume(B, D, C, Vector3d(1, 1, 1));
  REQUIRE(v2 < 0);
  auto r = core::measure_tet_quality(m);
  CHECK(r.elements == 2);
  CHECK(r.vertices == 5);
  CHECK(r.inverted == 1);
  REQUIRE(r.materials.size() == 2);
  CHECK(r.materials[0].material == 1);
  CHECK(r.materials[0].volume == Approx(1.0 / 3.0));
  CHECK(r.materials[1].volume == Approx(v2));
  CHECK(r.joe_liu_histogram.back() == 1);  // the regular tet
  CHECK(r.joe_liu_histogram.front() == 1);  // the inverted one
  CHECK(r.dihedral_min == Approx(54.735610317245346).margin(1e-9));
}
