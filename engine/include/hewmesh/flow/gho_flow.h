// Volume- and feature-preserving smoothing of a material-interface network by the anisotropic
// Giaquinta–Hildebrandt operator flow (paper section 4, eqs. 3–11):
//     ∂x/∂t = div(χ·|adj S|·∇H)·n + v·T
// discretised with P1 finite elements on the triangles (gho_kernels.h), χ from anisotropy_weight.h.
//
// Flows: gho (anisotropic χ), gho-iso (χ = 1, the paper's isotropic comparison), laplace (umbrella
// Laplacian x ← x + λ(c − x) on free vertices, λ = laplace_lambda per step, no volume correction: the
// classic shrinking baseline) and none (nothing moves; the report still measures).
//
// Time: positions are scaled by the mean edge length h̄ of the input, so dt is in units of h̄⁵ (□H n has
// units 1/length⁴). Taken in the unit cube, dt = 0.02 is ~10⁶ times the explicit stability limit of a
// fourth-order flow on a voxel-resolution mesh; in h̄-units the paper's dt = 0.02 is of the order of that
// limit. Each step is split into forward-Euler sub-steps of dt/n with n from the Gershgorin bound of
// the linearised rate (gho_rate_bound: the local product bound of gho_vertex_rate, safety factor
// cfl_safety = 1, i.e. the bound itself), capped at max_substeps (counted in cfl_limited_steps). When
// the cap binds, the step still covers dt: the stiff vertices whose local rate bound ρ_i exceeds
// ρ_cap = cfl_safety · 2 / dt_sub move with their velocity scaled by ρ_cap / ρ_i (a diagonal "mass
// scaling" of the explicit scheme: the scaled operator's Gershgorin bound is ρ_cap, so forward Euler
// stays stable; the per-step volume correction removes the first-order volume error the scaling
// makes). Why: the rate bound spreads over decades on a dual-contoured brain mesh, so unscaled every step
// would need hundreds of sub-steps or be cut short (scale_stiff = false keeps that behaviour). Modes
// above ρ_cap still decay at ρ_cap, i.e. by e^(−ρ_cap · steps · dt) ≈ e^(−400) over 100 steps with the
// defaults, so the slowed vertices lose nothing visible; the slow, long-wavelength modes that carry the
// smoothing are below the cap and evolve exactly. cfl_safety above 1 is not stable with the local bound
// (docs/method/gho_flow.md, History and measurements). Each step is planned from
// the largest rate bound of the previous step's first sub-step (the input's for the first step), so that
// the GPU evaluates the bounds inside its first update instead of in a separate pass read back before the
// plan; the stiff scaling always uses the current bounds (and applies whenever scale_stiff is on), so a
// lagging plan still keeps every vertex within its stable step. After each step the
// per-material volumes are restored by correct_volumes (preserve_volume; off for laplace). Vertices on curves where three or more
// materials/surfaces meet, and non-manifold vertices, are features and stay fixed (surface_topology.h).
// Precondition: check_surface_mesh holds. The mesh's vertices are updated in place.
#pragma once
#include <hewmesh/flow/anisotropy_weight.h>
#include <hewmesh/flow/gho_kernels.h>
#include <hewmesh/flow/sharpen_features.h>
#include <hewmesh/flow/surface_topology.h>
#include <hewmesh/progress.h>
#include <hewmesh/surface_mesh.h>

#include <Eigen/Core>
#include <array>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace hewmesh::flow {

enum class FlowKind { Gho, GhoIso, Laplace, None };
FlowKind parse_flow_kind(std::string_view s);  // gho | gho-iso | laplace | none; throws Error(InvalidInput)
const char* to_string(FlowKind k) noexcept;

struct GhoFlowParams {
  FlowKind flow = FlowKind::Gho;
  int steps = 100;                // paper: 100 anisotropic, 150 isotropic
  double dt = 0.02;               // in h̄-units (see above)
  double tangential = 2.5;        // v of eq. (11), per unit time, scaled by χ_i (features get none)
  AnisotropyParams anisotropy{};  // T and the pre-smoothing of the classified copy
  FeatureParams features{};       // gho only: edges and corners put back after the flow (sharpen_features.h)
  bool preserve_volume = true;    // correct_volumes after each step (gho, gho-iso)
  // Per-material volumes (mm³) for the correction to reach instead of the input's; a material not named
  // keeps its own, empty keeps every one's. For meshes of a coarser grid than their segmentation, whose
  // one-cell layers overstate thin tissues (run_pipeline passes the segmentation's voxel volumes). The
  // target goes linearly from the input's volumes to these over the first target_ramp × steps steps (at
  // least one), so that no step's correction is large, and stays there; the interfaces move along their
  // normals (volume_correction.h), the topology is the input's. Used by gho and gho-iso with
  // preserve_volume only.
  std::map<uint16_t, double> target_volumes;
  double target_ramp = 0.5;
  double cfl_safety = 1.0;        // sub-step = cfl_safety · 2 / rate bound (see above)
  int max_substeps = 2;
  bool scale_stiff = true;  // see above: slow the stiff vertices instead of shortening capped steps
  double laplace_lambda = 0.5;
};

struct GhoFlowReport {
  FlowKind flow = FlowKind::Gho;
  int steps = 0;
  long substeps = 0;
  int cfl_limited_steps = 0;
  std::size_t scaled_vertices = 0;  // largest number of stiff vertices slowed in one step
  std::size_t free_vertices = 0, fixed_vertices = 0;
  std::array<std::size_t, 5> chi_cases{};
  FeatureReport features{};
  std::map<uint16_t, double> volume_before, volume_after;  // mm³ per material
  double max_step_volume_drift = 0;  // largest relative volume change of one step before correction
  double rms_displacement = 0, max_displacement = 0;  // of surface vertices, mm
  double seconds = 0, kernel_seconds = 0;
  double setup_seconds = 0;  // topology, frame and χ (part of seconds)
  std::map<std::string, double> kernel_breakdown;  // GPU: device seconds per kernel
  std::string device = "cpu";
  double max_relative_volume_change() const;
};

// The per-material volumes (mm³) the correction after step `steps_done` (1..params.steps) restores:
// `before` (the input's) moved towards params.target_volumes as described there; `before`'s materials
// only, so the slots of the volume sums do not change.
std::map<uint16_t, double> flow_volume_target(const GhoFlowParams& params, const std::map<uint16_t, double>& before,
                                              int steps_done);
// The same after the last step (what the flow ends at, and what later volume restorations aim for).
inline std::map<uint16_t, double> flow_final_volumes(const GhoFlowParams& params, const std::map<uint16_t, double>& before) {
  return flow_volume_target(params, before, params.steps);
}

// Flow coordinates: y = (x − origin) / scale, scale = mean edge length.
struct FlowFrame {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  double scale = 1;
};
FlowFrame flow_frame(const SurfaceMesh& mesh);

// Sub-steps for one step of length dt at positions y (flow frame): count × dt_sub = dt, unless
// max_substeps capped the count (limited): then with scale_stiff, count × dt_sub = dt and vertices with
// a rate bound above rate_cap are slowed by rate_cap / rate; without it dt_sub is the stable size and
// the step is shorter.
struct SubstepPlan {
  int count = 1;
  double dt_sub = 0;
  bool limited = false;
  double rate_cap = 0;  // 0: no vertex is slowed
};
// The velocity factor of a vertex with rate bound `rate` under `plan` (1 unless it is stiff).
inline double stiff_scale(const SubstepPlan& plan, double rate) {
  return plan.rate_cap > 0 && rate > plan.rate_cap ? plan.rate_cap / rate : 1.0;
}
SubstepPlan gho_substep_plan(const std::vector<Eigen::Vector3d>& y, const SurfaceMesh& mesh, const SurfaceTopology& topo,
                             const std::vector<double>& chi, const GhoFlowParams& params);
// The plan for a given rate bound (gho_rate_bound; the tangential term's rate is added here).
SubstepPlan substep_plan_for_rate(double rate, const GhoFlowParams& params);
// The same from passes already evaluated at y.
SubstepPlan gho_substep_plan(const std::vector<Eigen::Vector3d>& y, const SurfaceMesh& mesh, const SurfaceTopology& topo,
                             const std::vector<GhoVertexGeometry>& geometry, const std::vector<GhoFaceFlux>& faces,
                             const GhoFlowParams& params);
// χ per vertex for a flow (all ones for gho-iso); fills report->chi_cases for gho.
std::vector<double> flow_weights(const SurfaceMesh& mesh, const SurfaceTopology& topo, const GhoFlowParams& params,
                                 GhoFlowReport* report);
// After a gho flow with params.features.enabled: sharpen_features on the mesh's vertices, then the
// per-material volumes restored to `target` (mm³) by correct_volumes; fills report.features. Every
// flow implementation (double, float, GPU) ends with it, in double on the CPU.
void finish_features(SurfaceMesh& mesh, const SurfaceTopology& topo, const GhoFlowParams& params,
                     const std::map<uint16_t, double>& target, GhoFlowReport& report);
// Fills volumes after and displacements, given the original positions.
void finish_flow_report(const SurfaceMesh& mesh, const std::vector<Eigen::Vector3d>& original, GhoFlowReport& report);

// progress: the fraction of steps done, reported after each step, and cancellation checked before
// each (Error(Cancelled), the mesh left as it was).
GhoFlowReport smooth_surface(SurfaceMesh& mesh, const GhoFlowParams& params = {}, const Progress& progress = {});

}  // namespace hewmesh::flow
