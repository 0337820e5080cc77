// Parts of a tet mesh opened on their own (tet_submesh.h): locked cut vertices, the whole mesh's roles
// restricted to the part, and splicing the parts back.
#include <catch2/catch.hpp>
#include <hewmesh/error.h>
#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/quality/tet_submesh.h>
#include <hewmesh/quality/vertex_roles.h>

#include <algorithm>
#include <set>
#include <vector>

#include "improve_meshes.h"

using namespace hewmesh;
using namespace hewmesh::quality;

namespace {

// Two parts: the tets whose first vertex lies below the median x, and the others.
std::vector<std::vector<int32_t>> halves(const TetMesh& m) {
  std::vector<double> xs;
  for (const auto& t : m.tets) xs.push_back(m.vertices[static_cast<std::size_t>(t[0])].x());
  std::vector<double> sorted = xs;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  const double mid = sorted[sorted.size() / 2];
  std::vector<std::vector<int32_t>> parts(2);
  for (std::size_t t = 0; t < m.tets.size(); ++t) parts[xs[t] < mid ? 0 : 1].push_back(static_cast<int32_t>(t));
  return parts;
}

std::multiset<std::array<int32_t, 4>> tet_set(const TetMesh& m) {
  std::multiset<std::array<int32_t, 4>> s;
  for (auto t : m.tets) {
    std::sort(t.begin(), t.end());
    s.insert(t);
  }
  return s;
}

}  // namespace

TEST_CASE("a part locks exactly the vertices it shares with other tets and carries the whole mesh's roles",
          "[quality][submesh]") {
  const TetMesh m = mesh::dual_contour_tet(test::random_blobs(14, 3, 8));
  const core::TetConnectivity whole(m);
  const VertexRoles roles = classify_vertices(whole);
  const auto counts = vertex_tet_counts(m);
  const auto parts = halves(m);
  std::vector<int> side(m.vertices.size(), 0);  // bit 0: used by part 0, bit 1: by part 1
  for (int p = 0; p < 2; ++p)
    for (int32_t t : parts[static_cast<std::size_t>(p)])
      for (int32_t v : m.tets[static_cast<std::size_t>(t)]) side[static_cast<std::size_t>(v)] |= 1 << p;
  int64_t locked_total = 0;
  for (int p = 0; p < 2; ++p) {
    const TetSubmesh s = extract_submesh(m, roles, counts, parts[static_cast<std::size_t>(p)]);
    REQUIRE(s.mesh.tets.size() == parts[static_cast<std::size_t>(p)].size());
    REQUIRE(s.roles.locked.size() == s.mesh.vertices.size());
    locked_total += s.locked;
    for (std::size_t l = 0; l < s.mesh.vertices.size(); ++l) {
      const auto g = static_cast<std::size_t>(s.to_global[l]);
      CHECK(s.mesh.vertices[l] == m.vertices[g]);
      CHECK(s.roles.original[l] == roles.original[g]);
      const bool shared = side[g] == 3;
      CHECK(static_cast<bool>(s.roles.locked[l]) == shared);
      if (shared) {
        CHECK(s.roles.role[l] == VertexRole::Corner);
        continue;
      }
      CHECK(s.roles.role[l] == roles.role[g]);
      // An unlocked vertex's surface star is whole (the same triangles, renumbered).
      auto [b, e] = s.roles.star_of(static_cast<int32_t>(l));
      auto [gb, ge] = roles.star_of(static_cast<int32_t>(g));
      REQUIRE(e - b == ge - gb);
      std::set<std::array<int32_t, 3>> local_star, global_star;
      for (const int32_t* i = b; i != e; ++i) {
        auto tri = s.roles.triangles[static_cast<std::size_t>(*i)].v;
        for (int32_t& v : tri) v = s.to_global[static_cast<std::size_t>(v)];
        local_star.insert(tri);
      }
      for (const int32_t* i = gb; i != ge; ++i) global_star.insert(roles.triangles[static_cast<std::size_t>(*i)].v);
      CHECK(local_star == global_star);
      if (roles.role[g] == VertexRole::Curve)
        for (int k = 0; k < 2; ++k)
          CHECK(s.to_global[static_cast<std::size_t>(s.roles.curve[l][static_cast<std::size_t>(k)])] ==
                roles.curve[g][static_cast<std::size_t>(k)]);
    }
  }
  const auto shared = std::count(side.begin(), side.end(), 3);
  CHECK(shared > 0);
  CHECK(locked_total == 2 * shared);
}

TEST_CASE("splicing unchanged parts gives the whole mesh back and a moved locked vertex is refused",
          "[quality][submesh]") {
  const TetMesh m = mesh::dual_contour_tet(test::nested_spheres(14, 3.5, 5.5));
  const core::TetConnectivity whole(m);
  VertexRoles roles = classify_vertices(whole);
  const auto counts = vertex_tet_counts(m);
  const auto halves_ = halves(m);
  std::vector<TetSubmesh> parts;
  for (const auto& h : halves_) parts.push_back(extract_submesh(m, roles, counts, h));
  // A part that gained a vertex: split nothing, just append an unused interior vertex to check numbering.
  parts[1].mesh.vertices.push_back({100, 100, 100});
  add_interior_vertex(parts[1].roles, {100, 100, 100});
  TetMesh spliced = m;
  VertexRoles spliced_roles = roles;
  splice_submeshes(spliced, spliced_roles, parts);
  REQUIRE(spliced.vertices.size() == m.vertices.size() + 1);
  CHECK(std::equal(m.vertices.begin(), m.vertices.end(), spliced.vertices.begin()));
  CHECK(spliced.vertices.back() == Eigen::Vector3d(100, 100, 100));
  CHECK(spliced_roles.role.size() == spliced.vertices.size());
  CHECK(tet_set(spliced) == tet_set(m));
  // Moving a locked vertex of part 0 must be refused.
  std::size_t locked = 0;
  while (!parts[0].roles.locked[locked]) ++locked;
  parts[0].mesh.vertices[locked] += Eigen::Vector3d(0.1, 0, 0);
  parts[1].mesh.vertices.pop_back();
  TetMesh again = m;
  VertexRoles again_roles = roles;
  CHECK_THROWS_AS(splice_submeshes(again, again_roles, parts), Error);
}
