#include <hewmesh/pipeline/mesh_postprocess.h>
#include <hewmesh/pipeline/command_reports.h>

#include <hewmesh/core/label_volumes.h>
#include <hewmesh/mesh/balance_label_volumes.h>
#include <hewmesh/mesh/downsample_labels.h>
#include <hewmesh/pipeline/head_report.h>
#include <hewmesh/segment/head_tissues.h>
#include <hewmesh/segment/head_topology.h>
#include <hewmesh/error.h>

#include <fmt/format.h>

#include <algorithm>

namespace hewmesh::pipeline {

using json = nlohmann::json;

namespace {

// Cancellation, then the one invariant a smoothing result must keep before anything is written.
void check_smoothed(const flow::InterfaceSmoothingReport& r, const Progress& progress, const char* kind) {
  progress.check_cancelled();
  if (r.inverted != 0)
    fail(ErrorKind::Internal, fmt::format("internal error: smoothing left {} inverted {}; nothing written", r.inverted, kind));
}

}  // namespace

flow::SmoothInterfacesReport smooth_tet_mesh(TetMesh& m, const flow::SmoothInterfacesParams& p, const flow::SurfaceFlowFn& flow,
                                             const Progress& progress) {
  flow::SmoothInterfacesReport r = flow::smooth_interfaces_with(m, p, flow, progress);
  check_smoothed(r, progress, "tets");
  return r;
}

flow::SmoothHexInterfacesReport smooth_hex_mesh(HexMesh& m, const flow::SmoothHexInterfacesParams& p, const flow::SurfaceFlowFn& flow,
                                                const Progress& progress) {
  flow::SmoothHexInterfacesReport r = flow::smooth_hex_interfaces_with(m, p, flow, progress);
  check_smoothed(r, progress, "hexes");
  return r;
}

HexMesh mesh_hex_smoothed_on(const flow::SurfaceFlowFn& flow, const LabelVolume& labels, const mesh::MeshHexParams& p,
                             const flow::SmoothHexInterfacesParams& sp, mesh::MeshHexReport* r,
                             flow::SmoothHexInterfacesReport* sr, const Progress& progress) {
  flow::SmoothHexInterfacesReport own;
  if (!sr) sr = &own;
  HexMesh m = flow::mesh_hex_smoothed(labels, p, sp, flow, r, sr, progress);
  check_smoothed(*sr, progress, "hexes");
  return m;
}

namespace {

// The keys both kinds of smoothing report.
json shared_smooth_json(const flow::InterfaceSmoothingReport& r, double seconds) {
  json mats = json::object();
  for (const auto& [m, v0] : r.volume_before) {
    const double v1 = r.volume_after.count(m) ? r.volume_after.at(m) : 0.0;
    mats[std::to_string(m)] = {{"before", v0}, {"after", v1}, {"relative_change", v0 != 0 ? (v1 - v0) / v0 : 0.0}};
  }
  const flow::GhoFlowReport& s = r.surface;
  return {{"device", s.device},
          {"flow", to_string(s.flow)},
          {"steps", s.steps},
          {"substeps", s.substeps},
          {"interface_vertices", s.free_vertices + s.fixed_vertices},
          {"fixed_vertices", s.fixed_vertices},
          {"volume", mats},
          {"max_relative_volume_change", r.max_relative_volume_change()},
          {"rms_displacement", s.rms_displacement},
          {"max_displacement", s.max_displacement},
          {"seconds", seconds},
          {"smoothing_seconds", r.seconds},
          {"extract_seconds", r.extract_seconds},
          {"flow_seconds", s.seconds},
          {"flow_setup_seconds", s.setup_seconds},
          {"kernel_seconds", s.kernel_seconds},
          {"kernel_breakdown", s.kernel_breakdown},
          {"interior_seconds", r.interior_seconds},
          {"interior_moves", r.interior_moves},
          {"pulled_back", r.pulled_back},
          {"volume_restored", r.volume_restored},
          {"inverted", r.inverted}};
}

void add_tet_smooth_keys(json& j, const flow::SmoothInterfacesReport& r) {
  j.update({{"reverted", r.reverted},
            {"intersections_found", r.intersections_found},
            {"intersection_rounds", r.intersection_rounds},
            {"intersection_halvings", r.intersection_halvings},
            {"intersection_reverted", r.intersection_reverted},
            {"intersection_seconds", r.intersection_seconds},
            {"surface_intersections", r.surface_intersections},
            {"gate_short", r.gate_short},
            {"gate_gap_rms", r.gate_gap_rms},
            {"gate_gap_max", r.gate_gap_max}});
}

void add_hex_smooth_keys(json& j, const flow::SmoothHexInterfacesReport& r) {
  j.update({{"hex_scaled_jacobian_min_before_optimisation", r.quality_before_optimize},
            {"hex_scaled_jacobian_min_after_optimisation", r.quality_after_optimize},
            {"hex_optimisation_moves", r.optimize_moves},
            {"hex_targets", r.targets},
            {"hex_targets_reached", r.targets_reached},
            {"hex_targets_partly", r.targets_partly},
            {"hex_moved_rms", r.moved_rms},
            {"hex_moved_max", r.moved_max},
            {"hex_target_gap_rms", r.target_gap_rms},
            {"hex_target_gap_max", r.target_gap_max},
            {"interface_angle_before", r.interface_angle_before},
            {"interface_angle_flow", r.interface_angle_flow},
            {"interface_angle_after", r.interface_angle_after}});
}

}  // namespace

json smooth_report_json(const flow::SmoothInterfacesReport& r, double seconds) {
  json j = shared_smooth_json(r, seconds);
  add_tet_smooth_keys(j, r);
  add_hex_smooth_keys(j, {});
  return j;
}

json smooth_report_json(const flow::SmoothHexInterfacesReport& r, double seconds) {
  json j = shared_smooth_json(r, seconds);
  add_tet_smooth_keys(j, {});
  add_hex_smooth_keys(j, r);
  return j;
}

json tet_quality_report_json(const core::TetQualityReport& q) {
  json mats = json::object();
  for (const auto& m : q.materials) mats[std::to_string(m.material)] = {{"elements", m.elements}, {"volume", m.volume}};
  return {{"vertices", q.vertices},
          {"elements", q.elements},
          {"materials", mats},
          {"dihedral_min", q.dihedral_min},
          {"dihedral_max", q.dihedral_max},
          {"joe_liu_min", q.joe_liu_min},
          {"joe_liu_mean", q.joe_liu_mean},
          {"inverted", q.inverted},
          {"histogram",
           {{"joe_liu", {{"range", {0.0, 1.0}}, {"counts", q.joe_liu_histogram}}},
            {"dihedral_min", {{"range", {0.0, 90.0}}, {"counts", q.dihedral_min_histogram}}},
            {"dihedral_max", {{"range", {90.0, 180.0}}, {"counts", q.dihedral_max_histogram}}}}}};
}

namespace {

json ops_json(const quality::OpCounts& c) { return {{"attempts", c.attempts}, {"successes", c.successes}}; }

template <class R>
json operations_json(const R& r) {
  return {{"flip_23", ops_json(r.flip_23)},
          {"flip_32", ops_json(r.flip_32)},
          {"flip_44", ops_json(r.flip_44)},
          {"edge_removal_5plus", ops_json(r.edge_removal_5plus)},
          {"edge_split", ops_json(r.edge_split)},
          {"smoothing", ops_json(r.smoothing)},
          {"cap_removal", ops_json(r.cap_removal)},
          {"cap_relabel", ops_json(r.cap_relabel)},
          {"interface_flip", ops_json(r.interface_flip)},
          {"surface_offset", ops_json(r.surface_offset)}};
}

}  // namespace

json improve_report_json(const quality::ImproveTetMeshReport& r) {
  json passes = json::array();
  for (const auto& p : r.passes)
    passes.push_back({{"pass", p.pass},
                      {"phase", p.phase},
                      {"operations", operations_json(p)},
                      {"not_applicable", p.not_applicable},
                      {"tets", p.tets},
                      {"bad_tets", p.bad_tets},
                      {"joe_liu_min", p.joe_liu_min},
                      {"dihedral_min", p.dihedral_min},
                      {"dihedral_max", p.dihedral_max},
                      {"seconds", p.seconds},
                      {"cpu_seconds", p.cpu_seconds},
                      {"stage_seconds",
                       {{"topological", p.topological_seconds}, {"smoothing", p.smoothing_seconds},
                        {"split", p.split_seconds}, {"caps", p.cap_seconds}, {"measure", p.measure_seconds}}},
                      {"restore_volumes",
                       {{"rounds", p.restore.rounds}, {"moved", p.restore.moved}, {"rejected", p.restore.rejected},
                        {"drift_before", p.restore.drift_before}, {"drift_after", p.restore.drift_after},
                        {"max_offset", p.restore.max_offset}, {"seconds", p.restore.seconds},
                        {"restamped_tets", p.restamped_tets}}}});
  json vol = json::object();
  for (const auto& mb : r.before.materials)
    for (const auto& ma : r.after.materials)
      if (ma.material == mb.material)
        vol[std::to_string(mb.material)] = {{"before", mb.volume}, {"after", ma.volume},
                                            {"relative_change", mb.volume != 0 ? (ma.volume - mb.volume) / mb.volume : 0.0}};
  const auto& fr = r.final_restore;
  return {{"before", tet_quality_report_json(r.before)},
          {"final_restore_volumes",
           {{"rounds", fr.rounds}, {"moved", fr.moved}, {"rejected", fr.rejected}, {"drift_before", fr.drift_before},
            {"drift_after", fr.drift_after}, {"max_offset", fr.max_offset}, {"seconds", fr.seconds}}},
          {"after", tet_quality_report_json(r.after)},
          {"operations", operations_json(r)},
          {"passes", passes},
          {"vertex_roles",
           {{"interior", r.interior_vertices}, {"surface", r.surface_vertices}, {"curve", r.curve_vertices},
            {"corner", r.corner_vertices}}},
          {"interface_hausdorff_before", r.interface_before.hausdorff},
          {"interface_hausdorff_after", r.interface_after.hausdorff},
          {"interface_mean_deviation_after", r.interface_after.mean},
          {"interface_gate", r.max_surface_deviation},
          {"material_volumes", vol},
          {"max_relative_volume_change", r.max_relative_volume_change},
          {"stop_reason", r.stop_reason},
          {"parts",
           {{"parts", r.parts}, {"locked_vertices", r.locked_vertices}, {"band_tets", r.band_tets},
            {"parts_seconds", r.parts_seconds}, {"band_seconds", r.band_seconds}}},
          {"cleanup",
           {{"short_tets_per_round", r.cleanup_short_tets}, {"tets", r.cleanup_tets}, {"seconds", r.cleanup_seconds},
            {"rescue_short_tets", r.rescue_short_tets}, {"rescue_left_tets", r.rescue_left_tets}}},
          {"surface_crossings", surface_crossings_json(r.crossings)},
          {"after_crossing_repair", after_repair_json(r)},
          {"improve_seconds", r.seconds}};
}

void require_embedded(const TetMesh& m, const std::string& what) {
  const core::TetSurfaceIntersectionReport x = core::find_tet_surface_intersections(m);
  if (x.search.count() > 0) fail(ErrorKind::Internal, tet_intersections_failure(what, x));
}

LabelVolume meshing_grid(const LabelVolume& input, int step) {
  if (step <= 1) return input;
  const std::array<int, 3> steps = mesh::isotropic_steps(input.grid, step);
  for (int a = 0; a < 3; ++a)
    if (input.grid.dims[static_cast<std::size_t>(a)] < steps[static_cast<std::size_t>(a)])
      fail(ErrorKind::InvalidInput, fmt::format("--step {}: the volume has only {} voxels along axis {}", step,
                                                input.grid.dims[static_cast<std::size_t>(a)], a));
  return mesh::downsample_labels(input, steps);
}

LabelVolume head_meshing_grid(const LabelVolume& input, int step, const segment::HeadTopologyParams& rules, json* report) {
  LabelVolume grid = meshing_grid(input, step);
  const bool shell = std::any_of(input.data.begin(), input.data.end(),
                                 [](uint16_t l) { return l == segment::kHeadSkull || l == segment::kHeadScalp; });
  if (step <= 1 || !shell) return grid;
  const segment::HeadTopologyReport tr = segment::enforce_head_topology(grid, rules);
  mesh::BalanceLabelVolumesParams bp;
  bp.forbidden = segment::head_forbidden_contacts(rules.allow_openings);
  bp.connectivity = rules.connectivity;
  // Closed (no openings): the grid's outside is background to the rules, as step 0 of the topology has it.
  if (!rules.allow_openings) bp.outside = segment::kHeadBackground;
  bp.sink = segment::kHeadBackground;  // the air outside the head: its volume is no tissue's
  const mesh::BalanceLabelVolumesReport br =
      mesh::balance_label_volumes(grid, input, mesh::isotropic_steps(input.grid, step), bp);
  if (report) {
    (*report)["head_topology"] = topology_json(tr);
    (*report)["volume_balance"] = balance_json(br);
  }
  return grid;
}

void use_source_voxels(std::vector<mesh::MaterialStats>& materials, const LabelVolume& source) {
  const core::LabelVolumes v = core::label_volumes(source);
  for (auto& s : materials) {
    s.voxels = v.count(s.material);
    s.voxel_volume = v.volume(s.material);
  }
}

std::map<uint16_t, double> source_volume_targets(const LabelVolume& source, const LabelVolume& grid, double max_change) {
  const core::LabelVolumes v = core::label_volumes(source), g = core::label_volumes(grid);
  std::map<uint16_t, double> t;
  for (std::size_t l = 1; l < v.voxels.size(); ++l) {
    const auto m = static_cast<uint32_t>(l);
    if (v.voxels[l] == 0 || g.count(m) == 0) continue;
    const double have = g.volume(m);
    t[static_cast<uint16_t>(l)] = std::clamp(v.volume(m), have * (1 - max_change), have * (1 + max_change));
  }
  return t;
}

}  // namespace hewmesh::pipeline
