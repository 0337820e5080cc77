// The tet stages: mesh_tet (or reuse tet_raw.vtu), smooth, improve, write_tet.
#include <hewmesh/core/label_volumes.h>
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/core/surface_intersections.h>
#include <hewmesh/core/tet_quality.h>
#include <hewmesh/error.h>
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/io/mesh_io.h>
#include <hewmesh/mesh/dual_contour_tet.h>
#include <hewmesh/mesh/dual_contour_tet_adaptive.h>
#include <hewmesh/pipeline/command_reports.h>
#include <hewmesh/pipeline/device_policy.h>
#include <hewmesh/pipeline/head_report.h>
#include <hewmesh/pipeline/mesh_postprocess.h>
#include <hewmesh/quality/improve_tet_mesh.h>

#include <hewmesh/core/progress_meter.h>

#include <fmt/format.h>

#include <memory>

#include "run_state.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace hewmesh::pipeline::detail {

namespace {

// The run report's tet quality section (hewmesh mesh's tet_quality_report_json has another shape).
json tet_quality_json(const core::TetQualityReport& q) {
  json mats = json::object();
  for (const auto& m : q.materials) mats[std::to_string(m.material)] = {{"elements", m.elements}, {"volume", m.volume}};
  return {{"vertices", q.vertices},         {"elements", q.elements},         {"materials", mats},
          {"dihedral_min", q.dihedral_min}, {"dihedral_max", q.dihedral_max}, {"joe_liu_min", q.joe_liu_min},
          {"joe_liu_mean", q.joe_liu_mean}, {"inverted", q.inverted},
          {"joe_liu_histogram", q.joe_liu_histogram},
          {"dihedral_min_histogram", q.dihedral_min_histogram},
          {"dihedral_max_histogram", q.dihedral_max_histogram}};
}

json improve_json(const quality::ImproveTetMeshReport& r) {
  auto pair = [](const quality::OpCounts& c) { return json{c.attempts, c.successes}; };
  json ops = {{"flip_23", pair(r.flip_23)},         {"flip_32", pair(r.flip_32)},
              {"flip_44", pair(r.flip_44)},         {"edge_removal_5plus", pair(r.edge_removal_5plus)},
              {"edge_split", pair(r.edge_split)},   {"smoothing", pair(r.smoothing)},
              {"cap_removal", pair(r.cap_removal)}, {"cap_relabel", pair(r.cap_relabel)},
              {"interface_flip", pair(r.interface_flip)}};
  return {{"before", tet_quality_json(r.before)},
          {"after", tet_quality_json(r.after)},
          {"operations_attempts_successes", ops},
          {"passes", r.passes.size()},
          {"max_relative_volume_change", r.max_relative_volume_change},
          {"interface_hausdorff", r.interface_after.hausdorff},
          {"interface_gate", r.max_surface_deviation},
          {"stop_reason", r.stop_reason},
          {"parts", r.parts},
          {"band_tets", r.band_tets},
          {"parts_seconds", r.parts_seconds},
          {"band_seconds", r.band_seconds},
          {"cleanup_short_tets", r.cleanup_short_tets},
          {"cleanup_seconds", r.cleanup_seconds},
          {"surface_crossings", surface_crossings_json(r.crossings)},
          {"after_crossing_repair", after_repair_json(r)},
          {"seconds", r.seconds}};
}

json smooth_json(const flow::SmoothInterfacesReport& r, double seconds) {
  json before = json::object(), after = json::object();
  for (const auto& [m, v] : r.volume_before) before[std::to_string(m)] = v;
  for (const auto& [m, v] : r.volume_after) after[std::to_string(m)] = v;
  return {{"flow", to_string(r.surface.flow)},
          {"steps", r.surface.steps},
          {"substeps", r.surface.substeps},
          {"volume_before", before},
          {"volume_after", after},
          {"max_relative_volume_change", r.max_relative_volume_change()},
          {"rms_displacement", r.surface.rms_displacement},
          {"max_displacement", r.surface.max_displacement},
          {"inverted", r.inverted},
          {"intersections_found", r.intersections_found},
          {"intersection_reverted", r.intersection_reverted},
          {"intersection_seconds", r.intersection_seconds},
          {"surface_intersections", r.surface_intersections},
          {"gate_short", r.gate_short},
          {"gate_gap_rms", r.gate_gap_rms},
          {"gate_gap_max", r.gate_gap_max},
          {"device", r.surface.device},
          {"kernel_seconds", r.surface.kernel_seconds},
          {"seconds", seconds}};
}

}  // namespace

mesh::TissueSizes tet_sizes(const PipelineParams& p) {
  if (p.tet_sizes.empty()) return {};
  if (!p.adaptive || !p.tet)
    fail(ErrorKind::InvalidInput, "--size " + p.tet_sizes + ": per-tissue sizes are for the adaptive tet mesh (--adaptive, --mesh tet)");
  const core::TissueTable names = p.head ? head_tissue_table() : p.tissues.value_or(core::TissueTable{});
  return mesh::parse_tissue_sizes(p.tet_sizes, names);
}

StageEnd mesh_tet(RunState& s, const Progress& progress) {
  mesh::DualContourTetReport rep;
  mesh::AdaptiveTetParams ap;
  ap.size = tet_sizes(s.p);
  if (s.p.adaptive) s.tet = mesh::dual_contour_tet_adaptive(s.mesh_labels, ap, &rep, progress);
  else s.tet = mesh::dual_contour_tet(s.mesh_labels, {}, &rep, progress);
  if (s.hooks.notice)
    for (const auto& line : pipeline::clamped_size_notes(rep.tissue_sizes, s.tissues)) s.hooks.notice(line);
  progress.check_cancelled();
  require_valid(s.tet, "dual contouring");
  auto q = core::measure_tet_quality(s.tet);
  json j = tet_quality_json(q);
  json mats = json::object();
  for (const auto& m : rep.materials) {
    mats[std::to_string(m.material)] = {{"elements", m.elements}, {"volume", m.volume}, {"voxel_volume", m.voxel_volume}};
    if (!s.tissues.empty()) mats[std::to_string(m.material)]["name"] = s.tissues.name(m.material);
  }
  j["materials"] = mats;
  j["bridged_faces"] = rep.bridged_faces;
  j["cored_cells"] = rep.cored_cells;
  if (s.p.adaptive) {
    j["adaptive"] = {{"max_level", ap.max_level}, {"cells_per_level", rep.cells_per_level}};
    if (!ap.size.empty()) j["adaptive"]["sizes"] = pipeline::tissue_sizes_json(rep.tissue_sizes, s.tissues);
  }
  j["seconds"] = rep.seconds;
  // tet_raw.vtu is what a run from Smooth resumes from; written only when a later stage changes the
  // mesh (otherwise it would be tet.vtu again).
  const bool changes_later = s.p.flow != flow::FlowKind::None || s.p.improve;
  if (changes_later) {
    // Written beside the flow from a copy (the flow moves s.tet's vertices).
    s.writes.add("mesh_tet", [copy = std::make_shared<const TetMesh>(s.tet), path = s.dir / "tet_raw.vtu", &s] {
      io::write_tet_mesh(*copy, path, s.write);
    });
    j["outputs"] = {"tet_raw.vtu"};
  } else {
    j["outputs"] = json::array();
  }
  s.json()["stages"]["mesh_tet"] = j;
  if (s.hooks.show_tet) s.hooks.show_tet(s.tet);
  return {fmt::format("{} vertices, {} tets{}", q.vertices, q.elements, changes_later ? " -> tet_raw.vtu" : "")};
}

StageEnd reuse_tet(RunState& s, const Progress&) {
  fs::path raw = s.dir / "tet_raw.vtu";
  if (!fs::exists(raw))
    fail(ErrorKind::InvalidInput,
         raw.string() + ": not found; --from smooth needs the tet_raw.vtu that a run with smoothing or improvement writes");
  s.tet = io::read_tet_mesh(raw);
  s.json()["stages"]["mesh_tet"] = {{"reused", "tet_raw.vtu"}};
  return {"reused tet_raw.vtu"};
}

namespace {

// The smoothing of run's tet mesh; with targets the segmentation's volumes (segmentation_volumes).
flow::SmoothInterfacesReport smooth_with(RunState& s, bool targets, const Progress& progress) {
  flow::SmoothInterfacesParams p;
  p.flow.flow = s.p.flow;
  p.flow.steps = s.p.flow_steps;
  p.gate_rounds = s.p.flow_gate_rounds;
  if (targets) p.flow.target_volumes = source_volume_targets(s.labels, s.mesh_labels, s.p.segmentation_volume_max_change);
  flow::SmoothInterfacesReport r = smooth_tet_mesh(s.tet, p, surface_flow(s.p.device, s.ctx.get()), progress);
  require_valid(s.tet, "interface smoothing");
  return r;
}

// Whether the improved mesh misses the improver's bounds (the rescue bounds: 20°, 150°, Joe–Liu 0.3).
bool misses_bounds(const quality::ImproveTetMeshReport& r) {
  const quality::ImproveTetMeshParams b;
  return r.after.dihedral_min < b.rescue_min_dihedral || r.after.dihedral_max > b.rescue_max_dihedral ||
         r.after.joe_liu_min < b.rescue_joe_liu;
}

}  // namespace

StageEnd smooth_tet(RunState& s, const Progress& progress) {
  const bool targets = s.p.segmentation_volumes && s.p.head && s.mesh_step > 1 && s.p.improve;
  if (targets) s.tet_before_targets = s.tet;
  core::Stopwatch clock;
  const flow::SmoothInterfacesReport r = smooth_with(s, targets, progress);
  s.json()["stages"]["smooth"] = smooth_json(r, clock.seconds());
  s.json()["stages"]["smooth"]["segmentation_volumes"] = targets;
  if (s.hooks.show_tet) s.hooks.show_tet(s.tet);
  return {fmt::format("{} {} steps, volume change {:.3f}%", to_string(r.surface.flow), r.surface.steps,
                      100 * r.max_relative_volume_change())};
}

StageEnd improve_tet(RunState& s, const Progress& progress) {
  quality::ImproveTetMeshReport r;
  const bool retry = s.tet_before_targets.has_value();
  core::ProgressMeter meter(progress);
  TetMesh improved = quality::improve_tet_mesh(s.tet, {}, &r, retry ? meter.part(0, 0.5) : progress);
  progress.check_cancelled();
  // Quality first: when the mesh taken to the segmentation's volumes misses the bounds (interfaces pushed
  // further than the mesh can follow: the head CT's one-cell CSF), it is smoothed again keeping the
  // meshing grid's volumes (balanced to the labels' in whole cells) and improved again.
  json dropped;
  if (retry && misses_bounds(r)) {
    dropped = {{"dihedral_min", r.after.dihedral_min}, {"dihedral_max", r.after.dihedral_max},
               {"joe_liu_min", r.after.joe_liu_min}, {"seconds", r.seconds}};
    s.tet = std::move(*s.tet_before_targets);
    core::Stopwatch clock;
    const flow::SmoothInterfacesReport sr = smooth_with(s, false, meter.part(0.5, 0.6));
    s.json()["stages"]["smooth"] = smooth_json(sr, clock.seconds());
    s.json()["stages"]["smooth"]["segmentation_volumes"] = false;
    r = {};
    improved = quality::improve_tet_mesh(s.tet, {}, &r, meter.part(0.6, 1));
    progress.check_cancelled();
  }
  s.tet_before_targets.reset();
  s.tet = std::move(improved);
  require_valid(s.tet, "quality improvement");
  s.json()["stages"]["improve"] = improve_json(r);
  if (!dropped.is_null()) s.json()["stages"]["improve"]["segmentation_volumes_dropped"] = dropped;
  if (s.hooks.show_tet) s.hooks.show_tet(s.tet);
  return {fmt::format("dihedral {:.1f}..{:.1f} deg, Joe-Liu min {:.3f}{}", r.after.dihedral_min, r.after.dihedral_max,
                      r.after.joe_liu_min, dropped.is_null() ? "" : " (smoothed again keeping the grid's volumes)")};
}

StageEnd write_tet(RunState& s, const Progress&) {
  // The final check: besides the invariants each stage's require_valid saw, the surfaces must not cross
  // (a mesh that overlaps itself has every tet positive, so only this search sees it); nothing is written
  // when they do.
  const core::TetSurfaceIntersectionReport crossings = core::find_tet_surface_intersections(s.tet);
  json& j = s.json()["stages"]["final_tet"];
  j["surface_intersections"] = tet_intersections_report_json(crossings);
  if (crossings.search.count() > 0) fail(ErrorKind::Internal, tet_intersections_failure("final tet mesh", crossings));
  // The files are written beside the hex join and the pictures (which only read s.tet).
  const std::vector<std::string> files = mesh_files(s.p, "tet");
  s.writes.add("write_tet", [&s, files] {
    io::OutputSet set;  // the stage's formats: all renamed into place together, or none
    for (const auto& f : files) io::write_tet_mesh(s.tet, s.dir / f, s.write);
    set.commit();
  });
  json x = std::move(j["surface_intersections"]);
  j = tet_quality_json(core::measure_tet_quality(s.tet));
  j["surface_intersections"] = std::move(x);
  // Each tissue's volume against the meshing grid's voxels (which the mesh keeps) and against the
  // segmentation's (which a coarser grid's majority vote and one-cell layers can miss by far).
  const core::LabelVolumes seg = core::label_volumes(s.labels), grid = core::label_volumes(s.mesh_labels);
  for (auto& [key, m] : j["materials"].items()) {
    const auto mat = static_cast<uint32_t>(std::stoul(key));
    const double v = m["volume"].get<double>(), vs = seg.volume(mat), vg = grid.volume(mat);
    m["grid_voxel_volume"] = vg;
    m["grid_deviation_percent"] = vg > 0 ? 100 * (v - vg) / vg : 0.0;
    m["voxel_volume"] = vs;
    m["volume_deviation_percent"] = vs > 0 ? 100 * (v - vs) / vs : 0.0;
  }
  j["outputs"] = files;
  return {fmt::format("{} (written beside the next stages)", fmt::join(files, ", "))};
}

}  // namespace hewmesh::pipeline::detail
