#include <hewmesh/quality/remove_cap.h>
#include <hewmesh/quality/surface_deviation.h>
#include <hewmesh/quality/tet_quality.h>

#include <algorithm>
#include <cmath>

namespace hewmesh::quality {
namespace {

std::array<int32_t, 3> face_of(const std::array<int32_t, 4>& k, int f) {
  const auto& lf = kTetFaces[static_cast<std::size_t>(f)];
  return {k[static_cast<std::size_t>(lf[0])], k[static_cast<std::size_t>(lf[1])], k[static_cast<std::size_t>(lf[2])]};
}



// Whether edge (c, d) lies on a boundary face.
bool boundary_edge(const TetConnectivity& mesh, int32_t c, int32_t d) {
  for (int32_t u : mesh.edge_tets(c, d)) {
    const auto& k = mesh.tets[static_cast<std::size_t>(u)];
    for (int f = 0; f < 4; ++f) {
      if (k[static_cast<std::size_t>(f)] == c || k[static_cast<std::size_t>(f)] == d) continue;  // f lacks c or d
      if (mesh.face_neighbour(u, face_of(k, f)) < 0) return true;
    }
  }
  return false;
}

}  // namespace

OpOutcome remove_boundary_cap(TetConnectivity& mesh, VertexRoles& roles, int32_t t, const RemoveCapParams& params,
                              double max_surface_deviation, VolumeBudget* budget) {
  const auto k = mesh.tets[static_cast<std::size_t>(t)];
  const uint16_t m = mesh.materials[static_cast<std::size_t>(t)];
  std::array<int32_t, 4> nb{};
  int boundary = 0;
  for (int f = 0; f < 4; ++f) {
    nb[static_cast<std::size_t>(f)] = mesh.face_neighbour(t, face_of(k, f));
    if (nb[static_cast<std::size_t>(f)] < 0) ++boundary;
  }
  if (boundary != 2) return OpOutcome::NotApplicable;
  const auto& p = mesh.vertices;
  const Eigen::Vector3d& x0 = p[static_cast<std::size_t>(k[0])];
  const Eigen::Vector3d& x1 = p[static_cast<std::size_t>(k[1])];
  const Eigen::Vector3d& x2 = p[static_cast<std::size_t>(k[2])];
  const Eigen::Vector3d& x3 = p[static_cast<std::size_t>(k[3])];
  bool bad = joe_liu_fast(x0, x1, x2, x3) < params.below_joe_liu;
  if (!bad)
    for (double a : dihedral_angles(x0, x1, x2, x3)) bad = bad || a < params.min_dihedral || a > params.max_dihedral;
  if (!bad) return OpOutcome::NotApplicable;
  // Faces opposite c and d are the boundary faces (they share ab); faces opposite a and b are exposed.
  std::array<int, 2> cd_local{}, ab_local{};
  int nc = 0, na = 0;
  for (int f = 0; f < 4; ++f) {
    if (nb[static_cast<std::size_t>(f)] < 0) cd_local[static_cast<std::size_t>(nc++)] = f;
    else ab_local[static_cast<std::size_t>(na++)] = f;
  }
  for (int f : ab_local)
    if (mesh.materials[static_cast<std::size_t>(nb[static_cast<std::size_t>(f)])] != m) return OpOutcome::NotApplicable;
  const int32_t a = k[static_cast<std::size_t>(ab_local[0])], b = k[static_cast<std::size_t>(ab_local[1])];
  const int32_t c = k[static_cast<std::size_t>(cd_local[0])], d = k[static_cast<std::size_t>(cd_local[1])];
  if (mesh.edge_tets(a, b).size() != 1) return OpOutcome::NotApplicable;
  if (boundary_edge(mesh, c, d)) return OpOutcome::NotApplicable;
  // Volume budget: the material loses the cap.
  const double volume = signed_volume(x0, x1, x2, x3);
  if (budget) {
    const double now = budget->change[m], next = now - volume;
    if (std::abs(next) > budget->fraction * budget->reference[m] && std::abs(next) > std::abs(now))
      return OpOutcome::Failed;
  }
  VertexRoles::Cap cap;
  cap.removed = {face_of(k, cd_local[0]), face_of(k, cd_local[1])};
  cap.exposed = {face_of(k, ab_local[0]), face_of(k, ab_local[1])};
  roles.caps.push_back(cap);
  if (cap_deviation(roles, mesh.vertices, roles.caps.size() - 1) > max_surface_deviation) {
    roles.caps.pop_back();
    return OpOutcome::Failed;
  }
  const auto index = static_cast<int32_t>(roles.caps.size() - 1);
  for (int32_t v : k) {
    const std::pair<int32_t, int32_t> key{v, index};
    roles.cap_vertices.insert(std::lower_bound(roles.cap_vertices.begin(), roles.cap_vertices.end(), key), key);
  }
  if (budget) budget->change[m] -= volume;
  mesh.replace({t}, {}, m);
  for (int32_t v : k) mesh.moved(v);  // the tets around the cap are worth revisiting

  return OpOutcome::Applied;
}

}  // namespace hewmesh::quality
