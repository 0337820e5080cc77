#include <hewmesh/flow/volume_correction.h>
#include <hewmesh/quality/restore_volumes.h>
#include <hewmesh/quality/surface_deviation.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>

namespace hewmesh::quality {
namespace {

// volume_offsets names materials by uint16_t; the outside of the mesh boundary gets a number no material
// uses, with no equation of its own (it is not in the targets), so a boundary patch moves its one material.
constexpr uint16_t kOutsideCode = 65535;

double tet_volume(const TetConnectivity& mesh, const std::array<int32_t, 4>& k) {
  const auto& a = mesh.vertices[static_cast<std::size_t>(k[0])];
  return (mesh.vertices[static_cast<std::size_t>(k[1])] - a)
             .dot((mesh.vertices[static_cast<std::size_t>(k[2])] - a).cross(mesh.vertices[static_cast<std::size_t>(k[3])] - a)) /
         6.0;
}

double worst_drift(const std::vector<double>& reference, const std::vector<double>& now) {
  double worst = 0;
  for (std::size_t m = 0; m < reference.size(); ++m)
    if (reference[m] > 0) worst = std::max(worst, std::abs(now[m] - reference[m]) / reference[m]);
  return worst;
}

bool next_to_cap(const VertexRoles& roles, int32_t v) {
  const auto it = std::lower_bound(roles.cap_vertices.begin(), roles.cap_vertices.end(), std::pair<int32_t, int32_t>{v, -1});
  return it != roles.cap_vertices.end() && it->first == v;
}

// ∂V_a/∂x_v for the material on the lower side of v's star (its triangles are oriented outwards from it):
// Σ over the star of (p1 − p0) × (p2 − p0) / 6, at the current positions.
Eigen::Vector3d volume_gradient(const TetConnectivity& mesh, const VertexRoles& roles, int32_t v) {
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  auto [b, e] = roles.star_of(v);
  for (const int32_t* s = b; s != e; ++s) {
    const auto& t = roles.triangles[static_cast<std::size_t>(*s)].v;
    const Eigen::Vector3d& p0 = mesh.vertices[static_cast<std::size_t>(t[0])];
    g += (mesh.vertices[static_cast<std::size_t>(t[1])] - p0).cross(mesh.vertices[static_cast<std::size_t>(t[2])] - p0);
  }
  return g / 6.0;
}

// The worst gate quality of the tets around v with v at x (0 if one would be inverted or flat).
double worst_around(const TetConnectivity& mesh, int32_t v, const Eigen::Vector3d& x, const RestoreVolumesParams& p) {
  double q = std::numeric_limits<double>::infinity();
  for (int32_t t : mesh.tets_of(v)) {
    const auto& k = mesh.tets[static_cast<std::size_t>(t)];
    const auto P = [&](int i) -> const Eigen::Vector3d& {
      const int32_t w = k[static_cast<std::size_t>(i)];
      return w == v ? x : mesh.vertices[static_cast<std::size_t>(w)];
    };
    const double qt = combined_quality(P(0), P(1), P(2), P(3), p.dihedral_weight, p.obtuse_bias);
    if (!(qt > 0)) return 0;
    q = std::min(q, qt);
  }
  return q;
}

struct Candidate {
  int32_t v = 0, patch = 0;
  Eigen::Vector3d normal;  // unit ∂V_a/∂x_v
};

// The movable surface vertices (not blocked) and their patches; patch_mass gets G_P.
std::vector<Candidate> candidates(const TetConnectivity& mesh, const VertexRoles& roles, const std::vector<char>& blocked,
                                  std::vector<std::array<uint16_t, 2>>& pairs, std::vector<double>& patch_mass) {
  std::map<std::pair<int32_t, int32_t>, int32_t> patch_of;
  std::vector<Candidate> out;
  pairs.clear();
  patch_mass.clear();
  for (std::size_t vi = 0; vi < roles.role.size(); ++vi) {
    const auto v = static_cast<int32_t>(vi);
    if (roles.role[vi] != VertexRole::Surface || blocked[vi] || next_to_cap(roles, v)) continue;
    auto [b, e] = roles.star_of(v);
    if (b == e) continue;
    const Eigen::Vector3d g = volume_gradient(mesh, roles, v);
    const double len = g.norm();
    if (!(len > 0)) continue;
    const auto& tri = roles.triangles[static_cast<std::size_t>(*b)];
    const std::pair<int32_t, int32_t> key{tri.material_a, tri.material_b};
    auto [it, fresh] = patch_of.try_emplace(key, static_cast<int32_t>(pairs.size()));
    if (fresh) {
      pairs.push_back({static_cast<uint16_t>(tri.material_a),
                       tri.material_b == kOutside ? kOutsideCode : static_cast<uint16_t>(tri.material_b)});
      patch_mass.push_back(0);
    }
    patch_mass[static_cast<std::size_t>(it->second)] += len;
    out.push_back({v, it->second, g / len});
  }
  return out;
}

}  // namespace

std::vector<double> live_material_volumes(const TetConnectivity& mesh) {
  std::vector<double> v(65536, 0.0);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    if (mesh.alive(static_cast<int32_t>(t))) v[mesh.materials[t]] += tet_volume(mesh, mesh.tets[t]);
  return v;
}

RestoreVolumesReport restore_volumes(TetConnectivity& mesh, VertexRoles& roles, const std::vector<double>& reference,
                                     const RestoreVolumesParams& params) {
  const auto t0 = std::chrono::steady_clock::now();
  RestoreVolumesReport rep;
  if (roles.shift.size() != roles.role.size()) roles.shift.resize(roles.role.size(), Eigen::Vector3d::Zero());
  std::map<uint16_t, double> target;
  for (std::size_t m = 0; m < reference.size(); ++m)
    if (reference[m] > 0) target[static_cast<uint16_t>(m)] = reference[m];
  std::vector<double> now = live_material_volumes(mesh);
  rep.drift_before = rep.drift_after = worst_drift(reference, now);
  std::vector<char> blocked(roles.role.size(), 0);
  std::vector<std::array<uint16_t, 2>> pairs;
  std::vector<double> mass;
  for (int round = 0; round < params.max_rounds && rep.drift_after > params.tolerance; ++round) {
    const std::vector<Candidate> cand = candidates(mesh, roles, blocked, pairs, mass);
    if (cand.empty()) break;
    std::map<uint16_t, double> measured;
    for (const auto& [m, v] : target) measured[m] = now[m];
    const std::vector<double> s = volume_offsets(target, measured, mass, pairs, nullptr);
    ++rep.rounds;
    int64_t moved = 0;
    for (const Candidate& c : cand) {
      const Eigen::Vector3d delta = s[static_cast<std::size_t>(c.patch)] * c.normal;
      if (!(delta.squaredNorm() > 0)) continue;
      const auto vi = static_cast<std::size_t>(c.v);
      const Eigen::Vector3d x = mesh.vertices[vi] + delta;
      const double before = worst_around(mesh, c.v, mesh.vertices[vi], params);
      const double after = worst_around(mesh, c.v, x, params);
      if (!(after > 0) || after < std::min(before, params.keep_above) ||
          !fan_within(roles, mesh.vertices, c.v, x, params.max_surface_deviation)) {
        blocked[vi] = 1;
        ++rep.rejected;
        continue;
      }
      mesh.vertices[vi] = x;
      roles.shift[vi] += delta;
      rep.max_offset = std::max(rep.max_offset, delta.norm());
      ++moved;
    }
    rep.moved += moved;
    now = live_material_volumes(mesh);
    rep.drift_after = worst_drift(reference, now);
    if (moved == 0) break;
  }
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace hewmesh::quality
