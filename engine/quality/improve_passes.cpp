#include "improve_passes.h"

#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/core/progress_meter.h>
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/error.h>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <time.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "improve_schedule.h"

namespace hewmesh::quality::detail {
namespace {

// CPU seconds of the calling thread (the parts run on several threads, so process CPU would add them up).
double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// What the passes of one run carry from one to the next: the volume budget, and what each schedule last
// looked at (mesh clock per tet slot / vertex), so that later passes revisit only what changed since.
struct RunState {
  VolumeBudget budget;
  Examined topo, split, cap, iflip, offset;
  std::vector<uint64_t> smooth_tried;
};

// The combined quality (dihedral_schedule 2: for every operation; 1: for choosing the vertices to smooth).
void use_combined(core::TetConnectivity& mesh, const ImproveTetMeshParams& params, bool on) {
  mesh.dihedral_weight = !on ? 0
                         : params.dihedral_schedule_angle > 0
                             ? params.smooth.smooth_below / std::sin(params.dihedral_schedule_angle * M_PI / 180)
                             : params.smooth.dihedral_weight;
  mesh.obtuse_bias = on ? params.smooth.obtuse_bias : 1;
}

// One pass (improve_tet_mesh.h, steps 1–4, the offsets, the restoration and the quality summary) into pr.
void run_pass(core::TetConnectivity& mesh, VertexRoles& roles, const ImproveTetMeshParams& params,
              const SmoothVerticesParams& smooth, RunState& s, ImprovePassReport& pr, core::ProgressMeter& meter) {
  const core::Stopwatch tp;
  const double cp = thread_cpu_seconds();
  core::Stopwatch ts;
  const auto stage = [&ts](double& seconds) { seconds = ts.lap(); };
  if (params.volume_ramp_passes > 0)
    s.budget.fraction = params.max_volume_change * std::min(1.0, pr.pass / params.volume_ramp_passes);
  if (params.face_swaps || params.edge_removal) topological_pass(mesh, params, s.topo, pr, meter);
  stage(pr.topological_seconds);
  if (params.smoothing) {
    use_combined(mesh, params, params.dihedral_schedule >= 1);
    const SmoothPassCounts c = smooth_vertices(mesh, roles, smooth, &s.budget, &s.smooth_tried, meter.cancellation());
    use_combined(mesh, params, params.dihedral_schedule >= 2);
    pr.smoothing = {c.attempts, c.successes};
  }
  stage(pr.smoothing_seconds);
  if (params.edge_split) split_pass(mesh, roles, params, smooth, s.split, pr, meter);
  stage(pr.split_seconds);
  if (params.cap_removal) cap_pass(mesh, roles, params, smooth.max_surface_deviation, s.budget, s.cap, pr, meter);
  if (params.interface_flips)
    interface_flip_pass(mesh, roles, params, smooth.max_surface_deviation, s.budget, s.iflip, pr, meter);
  stage(pr.cap_seconds);
  if (params.surface_offsets) {
    use_combined(mesh, params, true);
    offset_pass(mesh, roles, params, smooth, s.budget, s.offset, pr, meter);
    use_combined(mesh, params, params.dihedral_schedule >= 2);
  }
  if (params.restore_volumes) restore_pass(mesh, roles, params, smooth.max_surface_deviation, s.budget, pr, meter);
  measure_pass(mesh, roles, params, pr);
  stage(pr.measure_seconds);
  pr.seconds = tp.seconds();
  pr.cpu_seconds = thread_cpu_seconds() - cp;
}

// The progress a run judges its passes by: the best worst Joe–Liu and dihedral extremes so far, and the
// bad tets after the last pass.
struct Best {
  double joe_liu_min, dihedral_min, dihedral_max;
  int64_t bad_tets;
};

// Why the run stops after pass pr, or empty to go on (and then best takes pr in).
std::string stop_reason(const ImproveTetMeshParams& params, const ImprovePassReport& pr, Best& best) {
  if (params.target_min_dihedral > 0 && pr.dihedral_min >= params.target_min_dihedral) return "target_min_dihedral";
  if (pr.flip_23.successes + pr.flip_32.successes + pr.flip_44.successes + pr.edge_removal_5plus.successes +
          pr.edge_split.successes + pr.smoothing.successes + pr.cap_removal.successes + pr.cap_relabel.successes +
          pr.interface_flip.successes + pr.surface_offset.successes ==
      0)
    return "converged";  // nothing changed, so a further pass would look at nothing
  // Progress: the worst Joe–Liu or one of the dihedral extremes moved by a useful amount, or the bad
  // tets became fewer by min_pass_bad_drop (the worst tet of a pass can get worse while many bad tets are
  // still being repaired).
  const bool fewer_bad = static_cast<double>(pr.bad_tets) < (1 - params.min_pass_bad_drop) * static_cast<double>(best.bad_tets);
  best.bad_tets = pr.bad_tets;
  if (pr.joe_liu_min < best.joe_liu_min + params.min_pass_gain && pr.dihedral_min < best.dihedral_min + params.min_pass_angle &&
      pr.dihedral_max > best.dihedral_max - params.min_pass_angle && !fewer_bad)
    return "no_improvement";
  best.joe_liu_min = std::max(best.joe_liu_min, pr.joe_liu_min);
  best.dihedral_min = std::max(best.dihedral_min, pr.dihedral_min);
  best.dihedral_max = std::min(best.dihedral_max, pr.dihedral_max);
  return {};
}

}  // namespace

// The dihedral extremes are tracked as the extreme cosines of the face normals (the angle is monotone in them), so only
// two arccosines are taken instead of six per tet. Only the tets that can hold an extreme are looked at:
// every dihedral angle θ of a tet satisfies Joe–Liu ≤ √2 sin θ (with V = |e| h_c h_d sin θ / 6 for the
// angle at edge e and apex heights h_c, h_d, the squared edges sum to at least 2(|e|² + h_c² + h_d²), and
// AM–GM bounds the ratio), so a tet of Joe–Liu q has all its angles in [asin(q/√2), 180° − asin(q/√2)]. The
// tets below kFirst are measured in the sweep; those between it and the Joe–Liu that the extremes found so
// far require only when that is higher. The extremes are those of the full sweep, bit for bit (the same
// per-tet arithmetic, a minimum over a set that holds the extreme).
void measure_pass(const core::TetConnectivity& mesh, const VertexRoles& roles, const ImproveTetMeshParams& params,
                  ImprovePassReport& r) {
  static constexpr std::array<std::array<int, 2>, 6> kFacesAtEdge{{{2, 3}, {1, 3}, {1, 2}, {0, 3}, {0, 2}, {0, 1}}};
  constexpr double kFirst = 0.8;
  r.joe_liu_min = std::numeric_limits<double>::infinity();
  double cmin = 3, cmax = -3;  // cosines of the normals, clamped to [−1, 1]
  bool flat = false;
  const auto angles_of = [&](std::size_t t) {
    const auto& k = mesh.tets[t];
    const std::array<const Eigen::Vector3d*, 4> p{&mesh.vertices[static_cast<std::size_t>(k[0])],
                                                  &mesh.vertices[static_cast<std::size_t>(k[1])],
                                                  &mesh.vertices[static_cast<std::size_t>(k[2])],
                                                  &mesh.vertices[static_cast<std::size_t>(k[3])]};
    std::array<Eigen::Vector3d, 4> n;
    std::array<double, 4> n2;
    for (std::size_t i = 0; i < 4; ++i) {
      const auto& f = kTetFaces[i];
      const Eigen::Vector3d& p0 = *p[static_cast<std::size_t>(f[0])];
      n[i] = (*p[static_cast<std::size_t>(f[1])] - p0).cross(*p[static_cast<std::size_t>(f[2])] - p0);
      n2[i] = n[i].squaredNorm();
    }
    for (const auto& e : kFacesAtEdge) {
      const auto i = static_cast<std::size_t>(e[0]), j = static_cast<std::size_t>(e[1]);
      const double len2 = n2[i] * n2[j];
      if (!(len2 > 0)) {
        flat = true;
        continue;
      }
      const double c = std::clamp(n[i].dot(n[j]) / std::sqrt(len2), -1.0, 1.0);
      cmin = std::min(cmin, c);
      cmax = std::max(cmax, c);
    }
  };
  std::vector<double> quality(mesh.tets.size(), -1);  // Joe–Liu of the live tets not yet measured
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    if (!mesh.alive(static_cast<int32_t>(t))) continue;
    const auto& k = mesh.tets[t];
    if (!roles.locked.empty() &&
        (roles.is_locked(k[0]) || roles.is_locked(k[1]) || roles.is_locked(k[2]) || roles.is_locked(k[3])))
      continue;
    const double q = core::joe_liu_fast(mesh.vertices[static_cast<std::size_t>(k[0])], mesh.vertices[static_cast<std::size_t>(k[1])],
                                  mesh.vertices[static_cast<std::size_t>(k[2])], mesh.vertices[static_cast<std::size_t>(k[3])]);
    r.joe_liu_min = std::min(r.joe_liu_min, q);
    if (q < params.flip_below) ++r.bad_tets;
    ++r.tets;
    if (q < kFirst) angles_of(t);
    else quality[t] = q;
  }
  // As tet_quality.cpp: the dihedral angle is 180° − the angle between the two faces' normals.
  const auto angle_of = [](double c) { return 180.0 - std::acos(c) * 180.0 / 3.14159265358979323846; };
  // The Joe–Liu below which a tet could still hold an angle beyond the extremes found (with a margin for
  // rounding); every tet when nothing was found yet.
  double needed = std::numeric_limits<double>::infinity();
  if (cmax >= -1) {  // some angle was measured (then cmin <= 1 too)
    const double widest = std::max(flat ? 0.0 : angle_of(cmin), 180.0 - angle_of(cmax));
    if (widest < 89) needed = std::sqrt(2.0) * std::sin(widest * 3.14159265358979323846 / 180.0) * (1 + 1e-6) + 1e-9;
  }
  if (needed > kFirst)
    for (std::size_t t = 0; t < mesh.tets.size(); ++t)
      if (quality[t] >= kFirst && quality[t] < needed) angles_of(t);
  r.dihedral_min = flat ? 0.0 : cmin > 2 ? 180 : angle_of(cmin);
  r.dihedral_max = cmax < -2 ? 0.0 : angle_of(cmax);
}

void run_improvement(core::TetConnectivity& mesh, VertexRoles& roles, const ImproveTetMeshParams& params,
                     const SmoothVerticesParams& smooth, const ImprovePassReport& before, bool check_passes,
                     ImproveTetMeshReport& rep, const Progress& progress) {
  core::ProgressMeter meter(progress);
  use_combined(mesh, params, params.dihedral_schedule >= 2);
  RunState s{make_volume_budget(mesh, params.max_volume_change), {}, {}, {}, {}, {}, {}};
  Best best{before.joe_liu_min, before.dihedral_min, before.dihedral_max,
            before.bad_tets > 0 ? before.bad_tets : std::numeric_limits<int64_t>::max()};
  rep.stop_reason = "max_passes";
  for (int pass = 1; pass <= params.max_passes; ++pass) {
    meter.check_cancelled();
    ImprovePassReport pr;
    pr.pass = pass;
    run_pass(mesh, roles, params, smooth, s, pr, meter);
    if (check_passes) {
      const auto check = core::check_tet_mesh(mesh.to_mesh());
      if (!check.ok())
        fail(ErrorKind::Internal, "improve_tet_mesh pass " + std::to_string(pass) + " broke the mesh: " + check.summary());
    }
    add_counts(rep, pr);
    rep.passes.push_back(pr);
    if (meter.reporting())
      meter.report(static_cast<double>(pass) / params.max_passes,
                   fmt::format("pass {}: Joe-Liu min {:.3f}, dihedral {:.1f}..{:.1f} deg", pass, pr.joe_liu_min,
                               pr.dihedral_min, pr.dihedral_max));
    const std::string reason = stop_reason(params, pr, best);
    if (!reason.empty()) {
      rep.stop_reason = reason;
      break;
    }
  }
  if (params.restore_volumes) {  // restore_volumes.h: the output's volumes within restore.tolerance
    meter.check_cancelled();
    RestoreVolumesParams rp = params.restore;
    rp.max_surface_deviation = smooth.max_surface_deviation;
    rep.final_restore = restore_volumes(mesh, roles, s.budget.reference, rp, meter.cancellation());
  }
  meter.report(1, "passes done");
}

}  // namespace hewmesh::quality::detail
