#include <hewmesh/core/material_volumes.h>
#include <hewmesh/core/volume_offsets.h>
#include <hewmesh/quality/restore_volumes.h>
#include <hewmesh/quality/surface_deviation.h>
#include <hewmesh/core/progress_meter.h>
#include <hewmesh/core/stopwatch.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace hewmesh::quality {
namespace {

// volume_offsets names materials by uint16_t; the outside of the mesh boundary gets a number with no
// equation of its own (not in the targets), so a boundary patch moves its one material: the largest value
// not among the targets' materials (every material 0..65535 may be in the mesh).
uint16_t outside_code(const std::map<uint16_t, double>& target) {
  for (int code = 65535; code >= 0; --code)
    if (!target.count(static_cast<uint16_t>(code))) return static_cast<uint16_t>(code);
  fail(ErrorKind::InvalidInput, "volume restoration: every value 0..65535 is a material with a volume target");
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

// Even permutations of a tet that bring local vertex i first (orientation kept).
constexpr int kEven[4][4] = {{0, 1, 2, 3}, {1, 0, 3, 2}, {2, 3, 0, 1}, {3, 2, 1, 0}};

// ∂V_a/∂x_v, exactly (the volume is linear in one vertex): over the tets of material a around v, each
// brought to (x, b, c, d) positively oriented, whose volume is N·(b − x)/6 with N = (c − b) × (d − b).
// Taken from the tets rather than the surface triangles, so it needs no convention for their orientation
// (and boundary patches get the right sign).
Eigen::Vector3d volume_gradient(const core::TetConnectivity& mesh, int32_t v, int32_t material_a) {
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  for (int32_t t : mesh.tets_of(v)) {
    if (mesh.materials[static_cast<std::size_t>(t)] != material_a) continue;
    const auto& k = mesh.tets[static_cast<std::size_t>(t)];
    int li = 0;
    while (k[static_cast<std::size_t>(li)] != v) ++li;
    const auto* perm = kEven[li];
    const Eigen::Vector3d& b = mesh.vertices[static_cast<std::size_t>(k[static_cast<std::size_t>(perm[1])])];
    const Eigen::Vector3d& c = mesh.vertices[static_cast<std::size_t>(k[static_cast<std::size_t>(perm[2])])];
    const Eigen::Vector3d& d = mesh.vertices[static_cast<std::size_t>(k[static_cast<std::size_t>(perm[3])])];
    g -= (c - b).cross(d - b) / 6.0;
  }
  return g;
}

// The worst gate quality of the tets around v with v at x (0 if one would be inverted or flat). With `floor`,
// stops at the first tet at or below it and returns that tet's quality (the caller only asks whether the
// worst is above the floor).
double worst_around(const core::TetConnectivity& mesh, int32_t v, const Eigen::Vector3d& x, const RestoreVolumesParams& p,
                    double floor = -std::numeric_limits<double>::infinity()) {
  double q = std::numeric_limits<double>::infinity();
  for (int32_t t : mesh.tets_of(v)) {
    const auto& k = mesh.tets[static_cast<std::size_t>(t)];
    const auto P = [&](int i) -> const Eigen::Vector3d& {
      const int32_t w = k[static_cast<std::size_t>(i)];
      return w == v ? x : mesh.vertices[static_cast<std::size_t>(w)];
    };
    const double qt = core::combined_quality(P(0), P(1), P(2), P(3), p.dihedral_weight, p.obtuse_bias);
    if (!(qt > 0)) return 0;
    if (qt < floor) return qt;
    q = std::min(q, qt);
  }
  return q;
}

struct Candidate {
  int32_t v = 0, patch = 0;
  Eigen::Vector3d normal;  // unit ∂V_a/∂x_v
  double mass = 0;         // |∂V_a/∂x_v|
};

// The patch numbering (in order of first appearance), pairs and patch_mass (G_P, summed in candidate order)
// of a candidate list.
void number_patches(std::vector<Candidate>& cand, const std::vector<std::array<int32_t, 2>>& keys, uint16_t outside,
                    std::vector<std::array<uint16_t, 2>>& pairs, std::vector<double>& patch_mass) {
  std::map<std::pair<int32_t, int32_t>, int32_t> patch_of;
  pairs.clear();
  patch_mass.clear();
  for (std::size_t i = 0; i < cand.size(); ++i) {
    const std::pair<int32_t, int32_t> key{keys[i][0], keys[i][1]};
    auto [it, fresh] = patch_of.try_emplace(key, static_cast<int32_t>(pairs.size()));
    if (fresh) {
      pairs.push_back({static_cast<uint16_t>(key.first),
                       key.second == core::kOutside ? outside : static_cast<uint16_t>(key.second)});
      patch_mass.push_back(0);
    }
    patch_mass[static_cast<std::size_t>(it->second)] += cand[i].mass;
    cand[i].patch = it->second;
  }
}

// The movable surface vertices (not blocked) and their patches' material pairs (keys); number_patches gives
// the patches.
std::vector<Candidate> candidates(const core::TetConnectivity& mesh, const VertexRoles& roles, const std::vector<char>& blocked,
                                  std::vector<std::array<int32_t, 2>>& keys) {
  std::vector<Candidate> out;
  keys.clear();
  for (std::size_t vi = 0; vi < roles.role.size(); ++vi) {
    const auto v = static_cast<int32_t>(vi);
    if (roles.role[vi] != VertexRole::Surface || blocked[vi] || next_to_cap(roles, v)) continue;
    auto [b, e] = roles.star_of(v);
    if (b == e) continue;
    const auto& tri = roles.triangles[static_cast<std::size_t>(*b)];
    const Eigen::Vector3d g = volume_gradient(mesh, v, tri.material_a);
    const double len = g.norm();
    if (!(len > 0)) continue;
    keys.push_back({tri.material_a, tri.material_b});
    out.push_back({v, 0, g / len, len});
  }
  return out;
}

}  // namespace

RestoreVolumesReport restore_volumes(core::TetConnectivity& mesh, VertexRoles& roles, const std::vector<double>& reference,
                                     const RestoreVolumesParams& params, const Progress& progress) {
  const core::Stopwatch t0;
  core::ProgressMeter meter(progress);
  RestoreVolumesReport rep;
  if (roles.shift.size() != roles.role.size()) roles.shift.resize(roles.role.size(), Eigen::Vector3d::Zero());
  std::map<uint16_t, double> target;
  for (std::size_t m = 0; m < reference.size(); ++m)
    if (reference[m] > 0) target[static_cast<uint16_t>(m)] = reference[m];
  const uint16_t outside = outside_code(target);
  std::vector<double> now = core::live_material_volumes(mesh);
  rep.drift_before = rep.drift_after = worst_drift(reference, now);
  // blocked: a gate refused the vertex in this call; checked: its star passed the deviation pre-check;
  // moved_by: its offsets in this call (at most `limit` in all).
  std::vector<char> blocked(roles.role.size(), 0), checked(roles.role.size(), 0);
  std::vector<Eigen::Vector3d> moved_by(roles.role.size(), Eigen::Vector3d::Zero());
  const double limit = params.max_offset_fraction * params.max_surface_deviation;
  std::vector<std::array<uint16_t, 2>> pairs;
  std::vector<std::array<int32_t, 2>> keys;
  std::vector<double> mass;
  struct Undo {
    std::size_t v;
    Eigen::Vector3d delta;
  };
  std::vector<Undo> undo;
  // The gate quality of each tet at the current positions, computed when first asked for and dropped when
  // one of its vertices moves (a tet is shared by up to four candidates, asked about before each offset).
  std::vector<double> tet_quality(mesh.tets.size(), std::numeric_limits<double>::quiet_NaN());
  const auto forget = [&](int32_t v) {
    for (int32_t t : mesh.tets_of(v)) tet_quality[static_cast<std::size_t>(t)] = std::numeric_limits<double>::quiet_NaN();
  };
  // worst_around at v's current position, from the cache.
  const auto worst_now = [&](int32_t v) {
    double q = std::numeric_limits<double>::infinity();
    bool flat = false;
    for (int32_t t : mesh.tets_of(v)) {
      double& qt = tet_quality[static_cast<std::size_t>(t)];
      if (std::isnan(qt)) {
        const auto& k = mesh.tets[static_cast<std::size_t>(t)];
        const auto P = [&](int i) -> const Eigen::Vector3d& { return mesh.vertices[static_cast<std::size_t>(k[static_cast<std::size_t>(i)])]; };
        qt = core::combined_quality(P(0), P(1), P(2), P(3), params.dihedral_weight, params.obtuse_bias);
      }
      flat |= !(qt > 0);
      q = std::min(q, qt);
    }
    return flat ? 0.0 : q;
  };
  // Whether c's offset by delta passes every gate at the current positions (the deviation pre-check taken
  // once per call, see restore_volumes.h).
  const auto admissible = [&](const Candidate& c, const Eigen::Vector3d& delta) {
    const auto vi = static_cast<std::size_t>(c.v);
    if ((moved_by[vi] + delta).norm() > limit) return false;
    const double floor = std::min(worst_now(c.v), params.keep_above);
    const double after = worst_around(mesh, c.v, mesh.vertices[vi] + delta, params, floor);
    if (!(after > 0) || after < floor) return false;
    if (!checked[vi]) {
      checked[vi] = 1;
      if (!fan_within(roles, mesh.vertices, c.v, mesh.vertices[vi], params.max_surface_deviation - limit)) return false;
    }
    return true;
  };
  // The minimum-norm offsets, scaled down (all residuals by the same factor, so no material drifts further
  // to first order) where the largest would exceed what is left of `limit` this call.
  double used = 0;  // bound on every vertex's |moved_by|
  const auto offsets = [&]() {
    std::map<uint16_t, double> measured;
    for (const auto& [m, v] : target) measured[m] = now[m];
    std::vector<double> s = core::volume_offsets(target, measured, mass, pairs, nullptr);
    double largest = 0;
    for (double x : s) largest = std::max(largest, std::abs(x));
    const double left = limit - used;
    if (largest > left) {
      const double f = left > 0 ? left / largest : 0.0;
      for (double& x : s) x *= f;
    }
    return s;
  };
  for (int round = 0; round < params.max_rounds && rep.drift_after > params.tolerance; ++round) {
    meter.check_cancelled();
    // A dry run blocks the vertices whose offset a gate would refuse, and the offsets are solved again
    // without them: otherwise a patch that mostly cannot move leaves its material's share undone while the
    // other patches of the solution still move, and the drift can grow. Nothing moves in the dry run, so the
    // remaining candidates (normals, masses) are those of the first list, renumbered.
    std::vector<Candidate> cand = candidates(mesh, roles, blocked, keys);
    if (cand.empty()) break;
    number_patches(cand, keys, outside, pairs, mass);
    std::vector<double> s = offsets();
    {
      std::size_t kept = 0;
      for (std::size_t i = 0; i < cand.size(); ++i) {
        if (i % 1024 == 0) meter.check_cancelled();  // nothing has moved yet
        const Candidate& c = cand[i];
        if (!admissible(c, s[static_cast<std::size_t>(c.patch)] * c.normal)) {
          blocked[static_cast<std::size_t>(c.v)] = 1;
          ++rep.rejected;
          continue;
        }
        keys[kept] = keys[i];
        cand[kept++] = c;
      }
      cand.resize(kept);
      keys.resize(kept);
    }
    if (cand.empty()) break;
    meter.check_cancelled();
    number_patches(cand, keys, outside, pairs, mass);
    s = offsets();
    double largest = 0;
    for (double x : s) largest = std::max(largest, std::abs(x));
    if (!(largest > 0)) break;
    ++rep.rounds;
    undo.clear();
    for (const Candidate& c : cand) {
      const Eigen::Vector3d delta = s[static_cast<std::size_t>(c.patch)] * c.normal;
      if (!(delta.squaredNorm() > 0)) continue;
      const auto vi = static_cast<std::size_t>(c.v);
      if (!admissible(c, delta)) {  // neighbours moved since the dry run
        blocked[vi] = 1;
        ++rep.rejected;
        continue;
      }
      mesh.vertices[vi] += delta;
      moved_by[vi] += delta;
      roles.shift[vi] += delta;
      forget(c.v);
      undo.push_back({vi, delta});
    }
    const std::vector<double> next = core::live_material_volumes(mesh);
    const double drift = worst_drift(reference, next);
    if (!(drift < rep.drift_after)) {  // no better: take the round back (every offset is a pure translation)
      for (const Undo& u : undo) {
        forget(static_cast<int32_t>(u.v));
        mesh.vertices[u.v] -= u.delta;
        moved_by[u.v] -= u.delta;
        roles.shift[u.v] -= u.delta;
      }
      break;
    }
    used += largest;
    for (const Undo& u : undo) rep.max_offset = std::max(rep.max_offset, u.delta.norm());
    rep.moved += static_cast<int64_t>(undo.size());
    now = next;
    rep.drift_after = drift;
  }
  rep.seconds = t0.seconds();
  return rep;
}

}  // namespace hewmesh::quality
