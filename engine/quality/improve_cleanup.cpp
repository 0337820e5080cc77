#include "improve_cleanup.h"

#include <hewmesh/core/progress_meter.h>
#include <hewmesh/core/stopwatch.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>

#include <hewmesh/quality/repair_surface_crossings.h>

#include "improve_parts.h"

namespace hewmesh::quality::detail {
namespace {

// Whether a tet is short of the cleanup targets (ImproveTetMeshParams::cleanup_*).
bool short_of_targets(const TetMesh& m, std::size_t t, const ImproveTetMeshParams& params) {
  const auto& k = m.tets[t];
  const auto& a = m.vertices[static_cast<std::size_t>(k[0])];
  const auto& b = m.vertices[static_cast<std::size_t>(k[1])];
  const auto& c = m.vertices[static_cast<std::size_t>(k[2])];
  const auto& d = m.vertices[static_cast<std::size_t>(k[3])];
  if (core::joe_liu_fast(a, b, c, d) < params.cleanup_joe_liu) return true;
  // The dihedral angle θ at the edge of faces i and j has cos θ = −n_i·n_j / (|n_i||n_j|) (outward normals).
  const std::array<const Eigen::Vector3d*, 4> p{&a, &b, &c, &d};
  Eigen::Vector3d n[4];
  double len[4];
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& f = kTetFaces[i];
    const Eigen::Vector3d& p0 = *p[static_cast<std::size_t>(f[0])];
    n[i] = (*p[static_cast<std::size_t>(f[1])] - p0).cross(*p[static_cast<std::size_t>(f[2])] - p0);
    len[i] = n[i].norm();
    if (!(len[i] > 0)) return true;
  }
  const double c_min = std::cos(params.cleanup_min_dihedral * M_PI / 180);
  const double c_max = std::cos(params.cleanup_max_dihedral * M_PI / 180);
  for (std::size_t i = 0; i < 4; ++i)
    for (std::size_t j = i + 1; j < 4; ++j) {
      const double cos_theta = -n[i].dot(n[j]) / (len[i] * len[j]);
      if (cos_theta > c_min || cos_theta < c_max) return true;
    }
  return false;
}

// The tets short of `targets`' cleanup_* marked round their vertices (seed: the first such tet's number),
// and their number.
int32_t short_tets(const TetMesh& whole, const ImproveTetMeshParams& targets, std::vector<int32_t>& seed) {
  seed.assign(whole.vertices.size(), -1);
  int32_t n_short = 0;
  for (std::size_t t = 0; t < whole.tets.size(); ++t) {
    if (!short_of_targets(whole, t, targets)) continue;
    for (int32_t v : whole.tets[t])
      if (seed[static_cast<std::size_t>(v)] < 0) seed[static_cast<std::size_t>(v)] = n_short;
    ++n_short;
  }
  return n_short;
}

// One round on the regions round the seeded tets. Disjoint regions share a job (a part of several
// pieces): as many jobs as twice the parts, whatever the threads, so that the result does not depend on
// them.
void improve_round(TetMesh& whole, VertexRoles& roles, const std::vector<int32_t>& seed, const ImproveTetMeshParams& params,
                   const SmoothVerticesParams& smooth, int threads, ImproveTetMeshReport& rep, const Progress& progress) {
  core::ProgressMeter meter(progress);
  int regions = 0;
  const std::vector<int> region = grow_regions(whole, seed, params.band_rings, regions);
  meter.check_cancelled();
  for (int r : region) rep.cleanup_tets += r >= 0;
  const int jobs = std::min(regions, 2 * std::max(1, params.parts));
  std::vector<int> job = region;
  for (int& j : job)
    if (j >= 0) j %= jobs;
  run_phase(whole, roles, tets_by_job(job, jobs), params, smooth, threads, 3, rep, meter.part(0, 1));
}

// The tets short of the rescue bounds and of the cleanup targets.
std::pair<int64_t, int64_t> short_counts(const TetMesh& m, const ImproveTetMeshParams& params) {
  ImproveTetMeshParams bounds = params;
  bounds.cleanup_joe_liu = params.rescue_joe_liu;
  bounds.cleanup_min_dihedral = params.rescue_min_dihedral;
  bounds.cleanup_max_dihedral = params.rescue_max_dihedral;
  int64_t past = 0, below = 0;
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    if (short_of_targets(m, t, params)) {
      ++below;
      past += short_of_targets(m, t, bounds);
    }
  return {past, below};
}

}  // namespace

void cleanup_after_repair(TetMesh& whole, VertexRoles& roles, const std::vector<Eigen::Vector3d>& reference,
                          const std::vector<Eigen::Vector3d>& before, const ImproveTetMeshParams& params,
                          const SmoothVerticesParams& smooth, int threads, ImproveTetMeshReport& rep,
                          const Progress& progress) {
  core::ProgressMeter meter(progress);
  std::vector<int32_t> moved;
  for (std::size_t v = 0; v < before.size() && v < whole.vertices.size(); ++v)
    if (whole.vertices[v] != before[v]) moved.push_back(static_cast<int32_t>(v));
  rep.repair_moved_vertices = static_cast<int64_t>(moved.size());
  if (moved.empty() || params.cleanup_rounds <= 0) return;
  const auto [past, below] = short_counts(whole, params);
  rep.repair_short_tets = rep.repair_left_tets = past;
  if (below == 0) return;
  // The round runs on a copy of the report and of the mesh, kept only if it is better.
  const core::Stopwatch t0;
  ImproveTetMeshReport round = rep;
  round.cleanup_short_tets.clear();
  round.cleanup_tets = 0;
  TetMesh trial = whole;
  VertexRoles trial_roles = roles;
  for (int32_t v : moved) trial_roles.role[static_cast<std::size_t>(v)] = VertexRole::Corner;
  ImproveTetMeshParams once = params;
  once.cleanup_rounds = 1;
  once.rescue_deviation_scale = 1;  // the rescue's wider gate was spent before the repair
  cleanup(trial, trial_roles, once, smooth, threads, round, meter.part(0, 0.8));
  for (int32_t v : moved) trial_roles.role[static_cast<std::size_t>(v)] = roles.role[static_cast<std::size_t>(v)];
  meter.check_cancelled();
  std::vector<uint8_t> touched(trial.vertices.size(), 0);
  for (std::size_t v = 0; v < trial.vertices.size(); ++v)
    touched[v] = v >= whole.vertices.size() || trial.vertices[v] != whole.vertices[v];
  const RepairSurfaceCrossingsReport again = repair_surface_crossings(trial, reference, params.crossings, &touched);
  const auto [past2, below2] = short_counts(trial, params);
  const bool better = again.left == 0 && (past2 < past || (past2 == past && below2 < below));
  rep.repair_cleanup_seconds = t0.seconds();
  meter.report(1, "cleanup after the crossing repair done");
  if (!better) return;
  const double seconds = rep.repair_cleanup_seconds;
  const RepairSurfaceCrossingsReport first = rep.crossings;
  std::vector<int64_t> rounds = rep.cleanup_short_tets;
  rounds.insert(rounds.end(), round.cleanup_short_tets.begin(), round.cleanup_short_tets.end());
  const int64_t tets = rep.cleanup_tets + round.cleanup_tets;
  const double cleanup_seconds = rep.cleanup_seconds + round.cleanup_seconds;
  const int64_t rescue_short = rep.rescue_short_tets, rescue_left = rep.rescue_left_tets;
  rep = round;
  rep.cleanup_short_tets = rounds;
  rep.cleanup_tets = tets;
  rep.cleanup_seconds = cleanup_seconds;
  rep.rescue_short_tets = rescue_short;
  rep.rescue_left_tets = rescue_left;
  rep.crossings = first;
  rep.crossings.found += again.found;
  rep.crossings.inherited = std::max(first.inherited, again.inherited);
  rep.crossings.rounds += again.rounds;
  rep.crossings.parted += again.parted;
  rep.crossings.halved += again.halved;
  rep.crossings.reverted += again.reverted;
  rep.crossings.blocked += again.blocked;
  rep.crossings.seconds += again.seconds;
  rep.crossings.left = again.left;
  rep.repair_left_tets = past2;
  rep.repair_cleanup_kept = true;
  rep.repair_cleanup_seconds = seconds;
  whole = std::move(trial);
  roles = std::move(trial_roles);
}

void cleanup(TetMesh& whole, VertexRoles& roles, const ImproveTetMeshParams& params, const SmoothVerticesParams& smooth,
             int threads, ImproveTetMeshReport& rep, const Progress& progress) {
  const core::Stopwatch t3;
  core::ProgressMeter meter(progress);
  const double share = 1.0 / (std::max(0, params.cleanup_rounds) + 1);  // the rounds, then the rescue
  std::vector<int32_t> seed;
  for (int round = 0; round < params.cleanup_rounds; ++round) {
    meter.check_cancelled();
    const int32_t n_short = short_tets(whole, params, seed);
    meter.check_cancelled();
    if (n_short == 0) break;
    rep.cleanup_short_tets.push_back(n_short);
    improve_round(whole, roles, seed, params, smooth, threads, rep, meter.part(round * share, (round + 1) * share));
  }
  // The rescue: tets still short of the bounds after the rounds are mostly held by the interface deviation
  // gate (their surface vertices already as far from the input's surface as it allows); one more round
  // round the tets short of the targets, with that gate widened.
  if (params.cleanup_rounds > 0 && params.rescue_deviation_scale > 1) {
    ImproveTetMeshParams bounds = params;
    bounds.cleanup_joe_liu = params.rescue_joe_liu;
    bounds.cleanup_min_dihedral = params.rescue_min_dihedral;
    bounds.cleanup_max_dihedral = params.rescue_max_dihedral;
    meter.check_cancelled();
    rep.rescue_short_tets = short_tets(whole, bounds, seed);
    if (rep.rescue_short_tets > 0) {
      meter.check_cancelled();
      short_tets(whole, params, seed);
      SmoothVerticesParams wide = smooth;
      wide.max_surface_deviation *= params.rescue_deviation_scale;
      improve_round(whole, roles, seed, params, wide, threads, rep, meter.part(1 - share, 1));
      rep.rescue_left_tets = short_tets(whole, bounds, seed);
    }
  }
  meter.report(1, "cleanup done");
  rep.cleanup_seconds = t3.seconds();
}

}  // namespace hewmesh::quality::detail
