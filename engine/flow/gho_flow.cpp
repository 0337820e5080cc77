#include <hewmesh/error.h>
#include <hewmesh/flow/gho_flow.h>
#include <hewmesh/flow/gho_kernels.h>
#include <hewmesh/flow/volume_correction.h>
#include <hewmesh/core/progress_meter.h>
#include <hewmesh/core/stopwatch.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace hewmesh::flow {

using Eigen::Vector3d;

FlowKind parse_flow_kind(std::string_view s) {
  if (s == "gho") return FlowKind::Gho;
  if (s == "gho-iso") return FlowKind::GhoIso;
  if (s == "laplace") return FlowKind::Laplace;
  if (s == "none") return FlowKind::None;
  fail(ErrorKind::InvalidInput, "unknown flow '" + std::string(s) + "' (expected gho, gho-iso, laplace or none)");
}

const char* to_string(FlowKind k) noexcept {
  switch (k) {
    case FlowKind::Gho: return "gho";
    case FlowKind::GhoIso: return "gho-iso";
    case FlowKind::Laplace: return "laplace";
    case FlowKind::None: return "none";
  }
  return "?";
}

double GhoFlowReport::max_relative_volume_change() const {
  double worst = 0;
  for (const auto& [m, v0] : volume_before) {
    const auto it = volume_after.find(m);
    if (it != volume_after.end() && v0 != 0) worst = std::max(worst, std::abs(it->second - v0) / std::abs(v0));
  }
  return worst;
}

FlowFrame flow_frame(const SurfaceMesh& m) {
  FlowFrame f;
  if (m.vertices.empty()) return f;
  f.origin = m.vertices[0];
  for (const Vector3d& v : m.vertices) f.origin = f.origin.cwiseMin(v);
  double sum = 0;
  for (const auto& t : m.triangles)
    for (int e = 0; e < 3; ++e)
      sum += (m.vertices[static_cast<std::size_t>(t[e])] - m.vertices[static_cast<std::size_t>(t[(e + 1) % 3])]).norm();
  if (!m.triangles.empty() && sum > 0) f.scale = sum / (3.0 * double(m.triangles.size()));
  return f;
}

SubstepPlan gho_substep_plan(const std::vector<Vector3d>& y, const SurfaceMesh& m, const SurfaceTopology& t,
                             const std::vector<double>& chi, const GhoFlowParams& p) {
  const auto geo = gho_vertex_pass(y, m, t);
  return gho_substep_plan(y, m, t, geo, gho_face_pass(y, m, geo, chi), p);
}

SubstepPlan gho_substep_plan(const std::vector<Vector3d>& y, const SurfaceMesh& m, const SurfaceTopology& t,
                             const std::vector<GhoVertexGeometry>& geo, const std::vector<GhoFaceFlux>& faces,
                             const GhoFlowParams& p) {
  return substep_plan_for_rate(gho_rate_bound(y, m, t, geo, faces), p);
}

SubstepPlan substep_plan_for_rate(double rate_bound, const GhoFlowParams& p) {
  // The tangential term is a second-order (umbrella) flow: stable for dt·τ < 1.
  const double rate = std::max(rate_bound, p.tangential);
  const double dt_max = p.cfl_safety * 2.0 / std::max(rate, 1e-300);
  const double want = std::ceil(p.dt / dt_max);
  SubstepPlan plan;
  plan.count = static_cast<int>(std::clamp(want, 1.0, double(std::max(p.max_substeps, 1))));
  plan.limited = want > double(plan.count);
  plan.dt_sub = plan.limited && !p.scale_stiff ? dt_max : p.dt / double(plan.count);
  // The cap applies whenever stiff vertices are slowed: a plan made from an earlier rate bound (the
  // flow plans each step from the previous one's) still keeps every vertex within its stable step.
  if (p.scale_stiff) plan.rate_cap = p.cfl_safety * 2.0 / plan.dt_sub;
  return plan;
}

std::vector<double> flow_weights(const SurfaceMesh& m, const SurfaceTopology& t, const GhoFlowParams& p,
                                 GhoFlowReport* report) {
  if (p.flow != FlowKind::Gho) {
    std::vector<double> chi(m.vertices.size(), 0.0);
    for (std::size_t i = 0; i < chi.size(); ++i) chi[i] = t.free[i] ? 1.0 : 0.0;
    return chi;
  }
  AnisotropyReport ar;
  auto chi = anisotropy_weights(m, t, p.anisotropy, &ar);
  if (report) report->chi_cases = ar.cases;
  return chi;
}

std::map<uint16_t, double> flow_volume_target(const GhoFlowParams& p, const std::map<uint16_t, double>& before,
                                              int steps_done) {
  if (p.target_volumes.empty()) return before;
  const int ramp = std::max(1, static_cast<int>(std::ceil(p.target_ramp * p.steps)));
  const double f = std::clamp(double(steps_done) / ramp, 0.0, 1.0);
  std::map<uint16_t, double> t = before;
  for (auto& [mat, v] : t)
    if (const auto it = p.target_volumes.find(mat); it != p.target_volumes.end()) v += f * (it->second - v);
  return t;
}

void finish_features(SurfaceMesh& m, const SurfaceTopology& t, const GhoFlowParams& p,
                     const std::map<uint16_t, double>& target, GhoFlowReport& r) {
  if (p.flow != FlowKind::Gho || !p.features.enabled || p.steps == 0) return;
  r.features = sharpen_features(m.vertices, m, t, p.features);
  if (p.preserve_volume)
    for (int k = 0; k < 2; ++k) correct_volumes(m.vertices, m, t, target);
}

void finish_flow_report(const SurfaceMesh& m, const std::vector<Vector3d>& original, GhoFlowReport& r) {
  r.volume_after = material_volumes(m);
  double sq = 0, mx = 0;
  for (std::size_t i = 0; i < original.size(); ++i) {
    const double d = (m.vertices[i] - original[i]).norm();
    sq += d * d;
    mx = std::max(mx, d);
  }
  r.rms_displacement = original.empty() ? 0.0 : std::sqrt(sq / double(original.size()));
  r.max_displacement = mx;
}

namespace {

void laplace_step(std::vector<Vector3d>& y, std::vector<Vector3d>& next, const SurfaceTopology& t, double lambda) {
  for (std::size_t i = 0; i < y.size(); ++i) {
    next[i] = y[i];
    if (!t.free[i]) continue;
    Vector3d c = Vector3d::Zero();
    for (int32_t k = t.vv_offset[i]; k < t.vv_offset[i + 1]; ++k) c += y[static_cast<std::size_t>(t.vv_neighbor[static_cast<std::size_t>(k)])];
    c /= double(t.vv_offset[i + 1] - t.vv_offset[i]);
    next[i] = y[i] + lambda * (c - y[i]);
  }
  std::swap(y, next);
}

// scale: per-vertex velocity factors (stiff_scale), or empty for none.
void gho_substep(std::vector<Vector3d>& y, std::vector<Vector3d>& next, const SurfaceMesh& m, const SurfaceTopology& t,
                 const std::vector<double>& chi, double tangential, double dt,
                 const std::vector<GhoVertexGeometry>& geo, const std::vector<GhoFaceFlux>& faces,
                 const std::vector<double>& scale) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, y.size(), 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      const double h = scale.empty() ? dt : dt * scale[i];
      next[i] = y[i] + h * gho_vertex_velocity(y, m, t, i, geo, faces, chi, tangential);
    }
  });
  std::swap(y, next);
}

}  // namespace

GhoFlowReport smooth_surface(SurfaceMesh& mesh, const GhoFlowParams& p, const Progress& progress) {
  const core::Stopwatch t0;
  core::ProgressMeter meter(progress);
  if (p.steps < 0 || !(p.dt > 0) || !(p.cfl_safety > 0)) fail(ErrorKind::InvalidInput, "smooth: steps must be ≥ 0 and dt, cfl_safety > 0");
  GhoFlowReport r;
  r.flow = p.flow;
  const SurfaceTopology topo = build_surface_topology(mesh);
  meter.check_cancelled();
  r.free_vertices = topo.free_count();
  r.fixed_vertices = mesh.vertices.size() - r.free_vertices;
  r.volume_before = material_volumes(mesh);
  const std::vector<Vector3d> original = mesh.vertices;
  const FlowFrame frame = flow_frame(mesh);
  std::vector<Vector3d> y(mesh.vertices.size()), next(mesh.vertices.size());
  for (std::size_t i = 0; i < y.size(); ++i) y[i] = (mesh.vertices[i] - frame.origin) / frame.scale;
  std::map<uint16_t, double> target;
  auto set_target = [&](int steps_done) {
    for (const auto& [mat, v] : flow_volume_target(p, r.volume_before, steps_done))
      target[mat] = v / (frame.scale * frame.scale * frame.scale);
  };
  set_target(0);
  const std::vector<double> chi = flow_weights(mesh, topo, p, &r);
  meter.check_cancelled();
  r.setup_seconds = t0.seconds();
  if (p.flow != FlowKind::None) {
    // Each step is planned from the largest rate bound of the previous step's first sub-step (the input's
    // for the first step), so that the device can evaluate the bounds inside its first update instead of
    // in a pass of their own before the plan; the stiff scaling uses the current bounds.
    double planning_rate = 0;
    if (p.flow != FlowKind::Laplace) {
      const auto geo = gho_vertex_pass(y, mesh, topo);
      const std::vector<double> rates = gho_vertex_rates(mesh, topo, geo, gho_face_pass(y, mesh, geo, chi));
      planning_rate = rates.empty() ? 0.0 : *std::max_element(rates.begin(), rates.end());
    }
    std::vector<double> scale;
    std::vector<GhoVertexGeometry> geo;
    std::vector<GhoFaceFlux> faces;
    for (int s = 0; s < p.steps; ++s) {
      meter.check_cancelled();
      if (p.flow == FlowKind::Laplace) {
        laplace_step(y, next, topo, p.laplace_lambda);
      } else {
        const SubstepPlan plan = substep_plan_for_rate(planning_rate, p);
        r.cfl_limited_steps += plan.limited ? 1 : 0;
        r.substeps += plan.count;
        scale.clear();
        for (int k = 0; k < plan.count; ++k) {
          gho_vertex_pass(y, mesh, topo, geo);
          gho_face_pass(y, mesh, geo, chi, faces, k == 0);  // only the first sub-step reads the rate terms
          if (k == 0) {
            const std::vector<double> rates = gho_vertex_rates(mesh, topo, geo, faces);
            planning_rate = rates.empty() ? 0.0 : *std::max_element(rates.begin(), rates.end());
            if (plan.rate_cap > 0) {
              scale.resize(rates.size());
              std::size_t slowed = 0;
              for (std::size_t i = 0; i < rates.size(); ++i) {
                scale[i] = stiff_scale(plan, rates[i]);
                slowed += scale[i] < 1.0;
              }
              r.scaled_vertices = std::max(r.scaled_vertices, slowed);
            }
          }
          gho_substep(y, next, mesh, topo, chi, p.tangential, plan.dt_sub, geo, faces, scale);
        }
        // The correction moves along the last sub-step's normals (see correct_volumes).
        if (p.preserve_volume) set_target(s + 1);
        if (p.preserve_volume)
          r.max_step_volume_drift = std::max(r.max_step_volume_drift, correct_volumes(y, mesh, topo, target, geo));
      }
      ++r.steps;
      if (meter.reporting()) meter.report(double(r.steps) / p.steps, "step " + std::to_string(r.steps) + " of " + std::to_string(p.steps));
    }
  }
  // Only free vertices are written back: the frame's round trip is not exact in floating point.
  for (std::size_t i = 0; i < y.size(); ++i)
    if (topo.free[i] && p.flow != FlowKind::None) mesh.vertices[i] = frame.origin + frame.scale * y[i];
  finish_features(mesh, topo, p, flow_final_volumes(p, r.volume_before), r);
  finish_flow_report(mesh, original, r);
  r.seconds = t0.seconds();
  r.kernel_seconds = r.seconds;
  return r;
}

}  // namespace hewmesh::flow
