// check_tet_mesh, the oracle of the tet tests, fed hand-built bad meshes: each kind of defect is caught and
// counted under its own kind, and a good mesh passes.
#include <hewmesh/core/check_tet_mesh.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

using namespace hewmesh;

namespace {

// Two positively oriented tets sharing the face 1-2-3: the unit corner tet and one with apex (1,1,1).
TetMesh two_tets(uint16_t m0 = 1, uint16_t m1 = 1) {
  TetMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  m.tets = {{0, 1, 2, 3}, {1, 2, 3, 4}};
  m.materials = {m0, m1};
  return m;
}

int32_t add(TetMesh& m, Eigen::Vector3d p) {
  m.vertices.push_back(p);
  return static_cast<int32_t>(m.vertices.size() - 1);
}

bool has_kind(const core::TetMeshCheckReport& r, const char* kind) {
  for (const auto& e : r.examples)
    if (e.kind == kind) return true;
  return false;
}

core::TetMeshCheckParams with_intersections() {
  core::TetMeshCheckParams p;
  p.surface_intersections = true;
  return p;
}

}  // namespace

TEST_CASE("two tets sharing a face, of one or two materials, pass every check", "[check_tet_mesh]") {
  for (uint16_t m1 : {1, 2}) {
    const auto r = core::check_tet_mesh(two_tets(1, m1), with_intersections());
    INFO(r.summary());
    CHECK(r.ok());
    CHECK(r.boundary_faces == 6);
    CHECK(r.interface_faces == (m1 == 1 ? 0 : 1));
    CHECK(r.materials == (m1 == 1 ? 1 : 2));
  }
}

TEST_CASE("a misoriented tet is a non-positive tet and makes its shared face misoriented", "[check_tet_mesh]") {
  TetMesh m = two_tets();
  std::swap(m.tets[1][0], m.tets[1][1]);
  const auto r = core::check_tet_mesh(m);
  CHECK(r.non_positive_tets == 1);
  CHECK(r.misoriented_faces == 1);
  CHECK(has_kind(r, "non_positive_tet"));
  CHECK(has_kind(r, "misoriented_face"));
  CHECK_FALSE(r.ok());
}

TEST_CASE("a face used by three tets is overshared and leaves a hole (open edges) in a material's surface",
          "[check_tet_mesh]") {
  // A third tet, of material 2, on the shared face: the face belongs to no surface, so material 2's
  // surface is its tet's other three faces, open along the three edges of the face.
  TetMesh m = two_tets();
  m.tets.push_back({1, 2, 3, add(m, {0.9, 0.9, 0.9})});
  m.materials.push_back(2);
  const auto r = core::check_tet_mesh(m);
  INFO(r.summary());
  CHECK(r.overshared_faces == 1);
  CHECK(r.open_edges == 3);
  CHECK(has_kind(r, "overshared_face"));
  CHECK(has_kind(r, "open_edge"));
  CHECK_FALSE(r.ok());
}

TEST_CASE("two tets of one material meeting only along an edge give a non-manifold edge", "[check_tet_mesh]") {
  TetMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, -1, 0}, {0, 0, -1}};
  m.tets = {{0, 1, 2, 3}, {0, 1, 4, 5}};
  m.materials = {1, 1};
  const auto r = core::check_tet_mesh(m);
  INFO(r.summary());
  CHECK(r.non_manifold_edges == 1);
  CHECK(r.non_positive_tets == 0);
  CHECK(has_kind(r, "non_manifold_edge"));
  CHECK_FALSE(r.ok());
}

TEST_CASE("two tets of one material touching at a vertex only give a non-manifold vertex", "[check_tet_mesh]") {
  TetMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {-1, 0, 0}, {0, -1, 0}, {0, 0, -1}};
  m.tets = {{0, 1, 2, 3}, {0, 5, 4, 6}};
  m.materials = {4, 4};
  const auto r = core::check_tet_mesh(m);
  INFO(r.summary());
  CHECK(r.non_positive_tets == 0);
  CHECK(r.non_manifold_vertices == 1);
  CHECK(r.non_manifold_edges == 0);
  CHECK(has_kind(r, "non_manifold_vertex"));
  // Of two different materials the same contact is fine: each material's surface is a closed sphere.
  m.materials = {4, 5};
  CHECK(core::check_tet_mesh(m).ok());
}

TEST_CASE("an unused vertex and a duplicate vertex are each reported", "[check_tet_mesh]") {
  TetMesh m = two_tets();
  add(m, {5, 5, 5});
  auto r = core::check_tet_mesh(m);
  CHECK(r.unused_vertices == 1);
  CHECK(r.duplicate_vertices == 0);
  CHECK(has_kind(r, "unused_vertex"));

  m = two_tets();
  m.tets[1][3] = add(m, m.vertices[4] + Eigen::Vector3d(1e-12, 0, 0));  // within duplicate_tolerance
  r = core::check_tet_mesh(m);
  CHECK(r.duplicate_vertices == 1);
  CHECK(r.unused_vertices == 1);
  CHECK(has_kind(r, "duplicate_vertex"));
}

TEST_CASE("out-of-range and repeated vertex indices and a short material array are bad tets", "[check_tet_mesh]") {
  TetMesh m = two_tets();
  m.tets[1][3] = 99;
  CHECK(core::check_tet_mesh(m).bad_tets == 1);
  m.tets[1][3] = -1;
  CHECK(core::check_tet_mesh(m).bad_tets == 1);
  m = two_tets();
  m.tets[0][3] = m.tets[0][0];
  CHECK(core::check_tet_mesh(m).bad_tets == 1);
  m = two_tets();
  m.materials.pop_back();
  const auto r = core::check_tet_mesh(m);
  CHECK(r.bad_tets == 1);
  CHECK_FALSE(r.ok());
}

TEST_CASE("a NaN or infinite coordinate is a non-finite vertex", "[check_tet_mesh]") {
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    TetMesh m = two_tets();
    m.vertices[4].y() = bad;
    const auto r = core::check_tet_mesh(m, with_intersections());
    CHECK(r.non_finite_vertices == 1);
    CHECK(r.duplicate_vertices == 0);
    CHECK(has_kind(r, "non_finite_vertex"));
    CHECK_FALSE(r.ok());
  }
}

TEST_CASE("crossing interfaces: overlapping tets of two materials and a crack at a hanging vertex are caught "
          "by the surface-intersection check", "[check_tet_mesh]") {
  // A second tet of another material overlapping the first, with vertices of its own: every topological
  // check passes, only the geometry shows the surfaces crossing.
  TetMesh m = two_tets(1, 1);
  m.tets.pop_back();
  m.materials.pop_back();
  m.vertices.pop_back();
  const Eigen::Vector3d d(0.2, 0.2, 0.2);
  m.tets.push_back({add(m, m.vertices[0] + d), add(m, m.vertices[1] + d), add(m, m.vertices[2] + d), add(m, m.vertices[3] + d)});
  m.materials.push_back(2);
  CHECK(core::check_tet_mesh(m).ok());  // the search is off by default
  auto r = core::check_tet_mesh(m, with_intersections());
  CHECK(r.intersecting_faces > 0);
  CHECK(has_kind(r, "surface_intersection"));
  CHECK_FALSE(r.ok());

  // The second tet split in two at the middle of edge 1-2: the face 1-2-3 of the first tet now faces two
  // faces with a hanging vertex, a crack that is topologically closed on both sides.
  m = two_tets();
  const int32_t mid = add(m, (m.vertices[1] + m.vertices[2]) / 2);
  m.tets[1] = {1, mid, 3, 4};
  m.tets.push_back({mid, 2, 3, 4});
  m.materials.push_back(1);
  r = core::check_tet_mesh(m, with_intersections());
  INFO(r.summary());
  CHECK(r.non_positive_tets == 0);
  CHECK(r.intersecting_faces > 0);
  CHECK_FALSE(r.ok());
}
