#include <hewmesh/core/progress_meter.h>
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/error.h>
#include <hewmesh/quality/improve_tet_mesh.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "improve_cleanup.h"
#include "improve_parts.h"
#include "improve_passes.h"

namespace hewmesh::quality {
namespace {

// The shares of the progress: the passes (or parts and bands), the cleanup rounds, the crossing repair's
// cleanup, and the final measurement up to 1.
constexpr double kPassesEnd = 0.8, kCleanupEnd = 0.95, kRepairEnd = 0.97;

double mean_edge_length(const TetMesh& m) {
  double sum = 0;
  for (const auto& t : m.tets)
    for (const auto& e : kTetEdges)
      sum += (m.vertices[static_cast<std::size_t>(t[static_cast<std::size_t>(e[0])])] -
              m.vertices[static_cast<std::size_t>(t[static_cast<std::size_t>(e[1])])])
                 .norm();
  return m.tets.empty() ? 0 : sum / (6.0 * static_cast<double>(m.tets.size()));
}

// The smoothing parameters with the interface gate resolved against the whole input.
SmoothVerticesParams smoothing_params(const TetMesh& input, const ImproveTetMeshParams& params) {
  SmoothVerticesParams smooth = params.smooth;
  smooth.max_surface_deviation = params.max_surface_deviation >= 0
                                     ? params.max_surface_deviation
                                     : params.surface_deviation_fraction * mean_edge_length(input);
  return smooth;
}

void count_roles(const VertexRoles& roles, ImproveTetMeshReport& rep) {
  rep.interior_vertices = roles.counts[0];
  rep.surface_vertices = roles.counts[1];
  rep.curve_vertices = roles.counts[2];
  rep.corner_vertices = roles.counts[3];
}

void finish_report(const TetMesh& out, const VertexRoles& roles, const ImproveTetMeshParams& params,
                   const core::Stopwatch& t0, ImproveTetMeshReport& rep, core::ProgressMeter& meter) {
  meter.check_cancelled();
  rep.after = core::measure_tet_quality(out, params.histograms);
  rep.interface_after = measure_surface_deviation(roles, out.vertices, meter.cancellation());
  for (const auto& mb : rep.before.materials)
    for (const auto& ma : rep.after.materials)
      if (ma.material == mb.material && mb.volume > 0)
        rep.max_relative_volume_change =
            std::max(rep.max_relative_volume_change, std::abs(ma.volume - mb.volume) / mb.volume);
  rep.seconds = t0.seconds();
}

// The whole mesh at once (one part), then the cleanup.
TetMesh improve_whole(const TetMesh& input, const ImproveTetMeshParams& params, const SmoothVerticesParams& smooth,
                      VertexRoles& roles, ImproveTetMeshReport& rep, core::ProgressMeter& meter) {
  core::TetConnectivity mesh(input);
  meter.check_cancelled();
  roles = classify_vertices(mesh, meter.cancellation());
  count_roles(roles, rep);
  meter.check_cancelled();
  ImprovePassReport before;
  before.joe_liu_min = rep.before.joe_liu_min;
  before.dihedral_min = rep.before.dihedral_min;
  before.dihedral_max = rep.before.dihedral_max;
  const double passes_end = params.cleanup_rounds > 0 ? kPassesEnd : kCleanupEnd;
  detail::run_improvement(mesh, roles, params, smooth, before, params.check_each_pass, rep, meter.part(0, passes_end));
  TetMesh out = mesh.to_mesh();
  meter.check_cancelled();
  if (params.cleanup_rounds > 0) {
    const int threads = params.parts <= 1 ? 1 : detail::improvement_threads(params);
    detail::cleanup(out, roles, params, smooth, threads, rep, meter.part(passes_end, kCleanupEnd));
  }
  return out;
}

// The parts scheme (phases 1 and 2), then the cleanup.
TetMesh improve_parts(const TetMesh& input, const ImproveTetMeshParams& params, const SmoothVerticesParams& smooth,
                      int parts, VertexRoles& roles, ImproveTetMeshReport& rep, core::ProgressMeter& meter) {
  const int threads = detail::improvement_threads(params);
  rep.parts = parts;
  rep.stop_reason.clear();
  roles = classify_vertices(core::TetConnectivity(input), meter.cancellation());
  count_roles(roles, rep);
  meter.check_cancelled();
  TetMesh out = detail::improve_in_parts(input, params, smooth, parts, threads, roles, rep, meter.part(0, kPassesEnd));
  meter.check_cancelled();
  detail::cleanup(out, roles, params, smooth, threads, rep, meter.part(kPassesEnd, kCleanupEnd));
  return out;
}

}  // namespace

TetMesh improve_tet_mesh(const TetMesh& input, const ImproveTetMeshParams& params, ImproveTetMeshReport* report,
                         const Progress& progress) {
  const core::Stopwatch t0;
  core::ProgressMeter meter(progress);
  ImproveTetMeshReport local;
  ImproveTetMeshReport& rep = report ? *report : local;
  rep = {};
  rep.before = core::measure_tet_quality(input, params.histograms);
  meter.check_cancelled();
  if (rep.before.inverted > 0)
    fail(ErrorKind::InvalidInput, "improve_tet_mesh: the input has " + std::to_string(rep.before.inverted) +
                                      " inverted or flat tets; quality improvement needs a positively oriented mesh");
  const SmoothVerticesParams smooth = smoothing_params(input, params);
  rep.max_surface_deviation = smooth.max_surface_deviation;
  const int parts = detail::improvement_parts(input, params);
  VertexRoles roles;
  TetMesh out = parts > 1 ? improve_parts(input, params, smooth, parts, roles, rep, meter)
                          : improve_whole(input, params, smooth, roles, rep, meter);
  meter.check_cancelled();
  if (params.repair_crossings) {
    const std::vector<Eigen::Vector3d> before = out.vertices;
    rep.crossings = repair_surface_crossings(out, input.vertices, params.crossings);
    meter.check_cancelled();
    const int threads = parts <= 1 && params.parts <= 1 ? 1 : detail::improvement_threads(params);
    detail::cleanup_after_repair(out, roles, input.vertices, before, params, smooth, threads, rep,
                                 meter.part(kCleanupEnd, kRepairEnd));
  }
  finish_report(out, roles, params, t0, rep, meter);
  meter.report(1, "done");
  return out;
}

}  // namespace hewmesh::quality
