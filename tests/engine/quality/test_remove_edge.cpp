// Edge removal (Shewchuk's ring-polygon triangulation), including the 3-2 and 4-4 flips.
#include <catch2/catch.hpp>
#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/quality/remove_edge.h>
#include <hewmesh/core/tet_quality.h>

#include <cmath>
#include <random>

using namespace hewmesh;
using namespace hewmesh::quality;

namespace {

// The ring of n tets (a, b, u_i, u_{i+1}) around the edge a = (0,0,h), b = (0,0,−h), the ring on a circle of
// radius 1 running clockwise seen from a (so the tets are positive), each ring point jittered by `jitter`.
TetMesh edge_ring(int n, double h, double jitter = 0, unsigned seed = 1) {
  TetMesh m;
  m.vertices.push_back({0, 0, h});
  m.vertices.push_back({0, 0, -h});
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  for (int i = 0; i < n; ++i) {
    const double t = -2 * M_PI * i / n;
    m.vertices.push_back({std::cos(t) + u(rng), std::sin(t) + u(rng), u(rng)});
  }
  for (int i = 0; i < n; ++i) {
    m.tets.push_back({0, 1, 2 + i, 2 + (i + 1) % n});
    m.materials.push_back(1);
  }
  return m;
}

double total_volume(const TetMesh& m) { return core::measure_tet_quality(m).volume; }

}  // namespace

TEST_CASE("the ring of tets around an edge is positively oriented as built", "[quality][remove_edge]") {
  for (int n = 3; n <= 8; ++n) CHECK(core::measure_tet_quality(edge_ring(n, 1.0)).inverted == 0);
}

TEST_CASE("removing a long edge in a ring of three tets is the 3-2 flip and raises the worst quality",
          "[quality][remove_edge]") {
  const TetMesh m = edge_ring(3, 1.5);
  core::TetConnectivity c(m);
  const double before = core::measure_tet_quality(m).joe_liu_min;
  std::vector<int32_t> added;
  REQUIRE(remove_edge(c, 0, 1, {}, &added) == core::OpOutcome::Applied);
  CHECK(added.size() == 2);
  const TetMesh out = c.to_mesh();
  const auto q = core::measure_tet_quality(out);
  CHECK(q.inverted == 0);
  CHECK(q.joe_liu_min > before);
  CHECK(q.volume == Approx(total_volume(m)).epsilon(1e-12));
  CHECK(!c.has_edge(0, 1));
  CHECK(core::check_tet_mesh(out).ok());
}

TEST_CASE("removing the long axis of an elongated octahedron is the 4-4 flip", "[quality][remove_edge]") {
  const TetMesh m = edge_ring(4, 1.6);
  core::TetConnectivity c(m);
  std::vector<int32_t> added;
  REQUIRE(remove_edge(c, 0, 1, {}, &added) == core::OpOutcome::Applied);
  CHECK(added.size() == 4);
  const TetMesh out = c.to_mesh();
  CHECK(core::measure_tet_quality(out).joe_liu_min > core::measure_tet_quality(m).joe_liu_min);
  CHECK(core::check_tet_mesh(out).ok());
  // The new diagonal joins opposite ring points.
  CHECK((c.has_edge(2, 4) || c.has_edge(3, 5)));
}

TEST_CASE("removing a short edge of a good ring is rejected and leaves the mesh unchanged", "[quality][remove_edge]") {
  const TetMesh m = edge_ring(5, 0.5);
  core::TetConnectivity c(m);
  CHECK(remove_edge(c, 0, 1) == core::OpOutcome::Failed);
  const TetMesh out = c.to_mesh();
  CHECK(out.tets == m.tets);
}

TEST_CASE("an edge on a material interface or on the boundary is never removed", "[quality][remove_edge]") {
  TetMesh m = edge_ring(4, 1.6);
  m.materials[2] = 2;  // the ring now spans an interface
  core::TetConnectivity c(m);
  CHECK(remove_edge(c, 0, 1) == core::OpOutcome::NotApplicable);
  CHECK(c.to_mesh().tets == m.tets);
  TetMesh open = edge_ring(4, 1.6);
  open.tets.pop_back();  // an open ring: ab is on the boundary
  open.materials.pop_back();
  core::TetConnectivity o(open);
  CHECK(remove_edge(o, 0, 1) == core::OpOutcome::NotApplicable);
  CHECK(o.live_tet_count() == 3);
}

TEST_CASE("edge removal on jittered rings of 3 to 8 tets keeps volume, orientation and conformity",
          "[quality][remove_edge]") {
  int applied = 0;
  for (int n = 3; n <= 8; ++n)
    for (unsigned seed = 1; seed <= 20; ++seed) {
      const TetMesh m = edge_ring(n, 0.4 + 0.1 * seed, 0.25, seed);
      if (core::measure_tet_quality(m).inverted) continue;
      core::TetConnectivity c(m);
      const double before = core::measure_tet_quality(m).joe_liu_min;
      const core::OpOutcome o = remove_edge(c, 0, 1);
      const TetMesh out = c.to_mesh();
      if (o != core::OpOutcome::Applied) {
        CHECK(out.tets == m.tets);
        continue;
      }
      ++applied;
      const auto q = core::measure_tet_quality(out);
      CHECK(out.tets.size() == static_cast<std::size_t>(2 * (n - 2)));
      CHECK(q.inverted == 0);
      CHECK(q.joe_liu_min > before);
      CHECK(q.volume == Approx(total_volume(m)).epsilon(1e-9));
      CHECK(core::check_tet_mesh(out).ok());
    }
  CHECK(applied > 20);
}
