// The 2-3 face swap.
#include <catch2/catch.hpp>
#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/quality/flip_faces.h>
#include <hewmesh/core/tet_quality.h>

#include <cmath>

using namespace hewmesh;
using namespace hewmesh::quality;

namespace {

// Two tets on the unit-circumradius triangle pqr in z = 0, apices e = (ex, 0, h) above and d = (0, 0, −h) below.
TetMesh two_tets(double h, double ex = 0) {
  TetMesh m;
  m.vertices = {{1, 0, 0}, {-0.5, std::sqrt(3.0) / 2, 0}, {-0.5, -std::sqrt(3.0) / 2, 0}, {0, 0, -h}, {ex, 0, h}};
  // (q, p, r, d) and (p, q, r, e) are positive.
  m.tets = {{1, 0, 2, 3}, {0, 1, 2, 4}};
  m.materials = {1, 1};
  return m;
}

int face_opposite(const TetMesh& m, int tet, int32_t apex) {
  for (int i = 0; i < 4; ++i)
    if (m.tets[static_cast<std::size_t>(tet)][static_cast<std::size_t>(i)] == apex) return i;
  return -1;
}

}  // namespace

TEST_CASE("a 2-3 swap turns two flat tets on a shared face into three better ones", "[quality][flip_faces]") {
  const TetMesh m = two_tets(0.2);
  REQUIRE(core::measure_tet_quality(m).inverted == 0);
  core::TetConnectivity c(m);
  std::vector<int32_t> added;
  REQUIRE(flip_23(c, 0, face_opposite(m, 0, 3), {}, &added) == core::OpOutcome::Applied);
  CHECK(added.size() == 3);
  const TetMesh out = c.to_mesh();
  const auto q = core::measure_tet_quality(out);
  CHECK(q.inverted == 0);
  CHECK(q.joe_liu_min > core::measure_tet_quality(m).joe_liu_min + 0.05);
  CHECK(q.volume == Approx(core::measure_tet_quality(m).volume).epsilon(1e-12));
  CHECK(c.has_edge(3, 4));
  CHECK(core::check_tet_mesh(out).ok());
}

TEST_CASE("a 2-3 swap that would lower the worst quality is rejected", "[quality][flip_faces]") {
  const TetMesh m = two_tets(1.5);  // two good tets; the three around de would be needles
  core::TetConnectivity c(m);
  CHECK(flip_23(c, 0, face_opposite(m, 0, 3)) == core::OpOutcome::Failed);
  CHECK(c.to_mesh().tets == m.tets);
}

TEST_CASE("a 2-3 swap whose new edge misses the shared face would invert a tet and is rejected",
          "[quality][flip_faces]") {
  const TetMesh m = two_tets(0.2, 2.5);
  REQUIRE(core::measure_tet_quality(m).inverted == 0);
  core::TetConnectivity c(m);
  CHECK(flip_23(c, 0, face_opposite(m, 0, 3)) == core::OpOutcome::Failed);
  CHECK(c.to_mesh().tets == m.tets);
}

TEST_CASE("interface and boundary faces are never swapped", "[quality][flip_faces]") {
  TetMesh m = two_tets(0.2);
  m.materials[1] = 2;
  core::TetConnectivity c(m);
  CHECK(flip_23(c, 0, face_opposite(m, 0, 3)) == core::OpOutcome::NotApplicable);
  CHECK(c.to_mesh().tets == m.tets);
  // Any other face of tet 0 is on the boundary.
  core::TetConnectivity b(two_tets(0.2));
  for (int f = 0; f < 4; ++f)
    if (f != face_opposite(m, 0, 3)) CHECK(flip_23(b, 0, f) == core::OpOutcome::NotApplicable);
}
