#include "hex_stage.h"

#include <hewmesh/core/hex_quality.h>
#include <hewmesh/core/label_volumes.h>
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/error.h>
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/io/mesh_io.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/mesh/mesh_hex_octree.h>
#include <hewmesh/pipeline/device_policy.h>
#include <hewmesh/pipeline/mesh_postprocess.h>
#include <hewmesh/segment/head_tissues.h>

#include <fmt/format.h>

#include <cmath>

namespace hewmesh::pipeline::detail {

using json = nlohmann::json;

namespace {

// The hex mesh on the meshing grid: adaptive, the 2:1 octree of pillowed sheets, the flow then smoothing
// the finished mesh (as hewmesh mesh --type hex --adaptive --flow), its optimisation keeping SJ up;
// uniform with a flow, smoothed while meshing (mesh_hex_smoothed: vertices to their flow positions as far
// as the quality gate allows); else plain mesh_hex. r, sr and adaptive get the reports.
HexMesh mesh_hex_on_grid(const PipelineParams& p, const LabelVolume& labels, const LabelVolume& mesh_labels, const flow::SurfaceFlowFn& flow,
                         const Progress& progress, mesh::MeshHexReport& r, flow::SmoothHexInterfacesReport& sr, json& adaptive) {
  mesh::MeshHexParams hp;
  hp.pillow = p.pillow;
  // The repair of non-manifold voxels keeps the head's rules (the grid's topology step made them hold).
  if (p.head) hp.contour.forbidden = segment::head_forbidden_contacts(p.head->allow_openings);
  flow::SmoothHexInterfacesParams sp;
  sp.flow.flow = p.flow;
  sp.flow.steps = p.flow_steps;
  // Targets where the meshing grid is coarser than the labels (mesh_step > 1).
  if (p.segmentation_volumes && p.head && mesh_labels.grid.dims != labels.grid.dims) sp.flow.target_volumes = source_volume_targets(labels, mesh_labels, p.segmentation_volume_max_change);
  if (p.adaptive) {
    mesh::MeshHexOctreeParams op;
    op.hex = hp;
    mesh::MeshHexOctreeReport orp;
    HexMesh m = mesh::mesh_hex_octree(mesh_labels, op, &orp);
    r.contour = orp.contour;
    r.quality = orp.quality;
    r.seconds = orp.seconds;
    adaptive = {{"scheme", "octree"}, {"levels", op.levels}, {"level_hexes", orp.level_hexes}, {"transition_hexes", orp.transition_hexes}};
    progress.check_cancelled();
    if (sp.flow.flow != flow::FlowKind::None) {
      sr = smooth_hex_mesh(m, sp, flow, progress);
      r.quality = core::measure_hex_quality(m);
    }
    return m;
  }
  if (sp.flow.flow != flow::FlowKind::None) return mesh_hex_smoothed_on(flow, mesh_labels, hp, sp, &r, &sr, progress);
  return mesh::mesh_hex(mesh_labels, hp, &r);
}

// Per-material elements and volumes against the segmentation's own voxels (not the meshing grid's);
// deviation gets the largest |volume deviation| in percent.
json hex_materials_json(const core::HexQualityReport& q, const LabelVolume& labels, double& deviation) {
  const core::LabelVolumes voxels = core::label_volumes(labels);
  json mats = json::object();
  deviation = 0;
  for (const auto& m : q.materials) {
    const double v = voxels.volume(m.material), d = v > 0 ? 100 * (m.volume - v) / v : 0.0;
    deviation = std::max(deviation, std::abs(d));
    mats[std::to_string(m.material)] = {{"elements", m.elements}, {"volume", m.volume}, {"voxel_volume", v}, {"volume_deviation_percent", d}};
  }
  return mats;
}

StageEnd adopt_hex(RunState& s, HexResult&& h) {
  s.hex = std::move(h.hex);
  s.json()["stages"]["mesh_hex"] = std::move(h.mesh_hex);
  if (!h.smooth_hex.is_null()) s.json()["stages"]["smooth_hex"] = std::move(h.smooth_hex);
  if (s.hooks.show_hex) s.hooks.show_hex(s.hex);
  return {std::move(h.summary)};
}

}  // namespace

HexResult make_hex(const PipelineParams& p, const LabelVolume& labels, const LabelVolume& mesh_labels, const flow::SurfaceFlowFn& flow,
                   const std::filesystem::path& dir, const io::MeshWriteOptions& names, const Progress& progress) {
  HexResult out;
  mesh::MeshHexReport r;
  flow::SmoothHexInterfacesReport sr;
  json adaptive;
  core::Stopwatch clock;
  out.hex = mesh_hex_on_grid(p, labels, mesh_labels, flow, progress, r, sr, adaptive);
  const double hex_seconds = clock.seconds();
  progress.check_cancelled();
  const auto& q = r.quality;
  if (q.inverted != 0) fail(ErrorKind::Internal, fmt::format("hex meshing left {} inverted hexes", q.inverted));
  json outs = json::array();
  io::OutputSet set;  // the stage's formats: all renamed into place together, or none
  for (const auto& f : mesh_files(p, "hex")) {
    io::write_hex_mesh(out.hex, dir / f, names);
    outs.push_back(f);
  }
  set.commit();
  double deviation = 0;
  json mats = hex_materials_json(q, labels, deviation);
  out.mesh_hex = {{"vertices", q.vertices},

                  {"volume_deviation_max_percent", deviation},
                  {"elements", q.elements},
                  {"materials", mats},
                  {"scaled_jacobian_min", q.scaled_jacobian_min},
                  {"scaled_jacobian_mean", q.scaled_jacobian_mean},
                  {"condition_max", q.condition_max},
                  {"inverted", q.inverted},
                  {"scaled_jacobian_histogram", q.scaled_jacobian_histogram},
                  {"seconds", r.seconds},
                  {"outputs", outs}};
  if (p.adaptive) out.mesh_hex["adaptive"] = adaptive;
  const bool smoothed = p.flow != flow::FlowKind::None;
  // Its own section (a table in report.html): the smoothing done inside the mesh_hex stage.
  if (smoothed) out.smooth_hex = smooth_report_json(sr, hex_seconds);
  const std::string smooth_note = !smoothed ? std::string()
      : fmt::format(", {} smoothed (mean interface angle {:.1f} -> {:.1f} deg)", to_string(sr.surface.flow), sr.interface_angle_before,
                    sr.interface_angle_after);
  out.summary = fmt::format("{} hexes, scaled Jacobian min {:.3f}, condition max {:.2f}, volumes within {:.2f}%{}", q.elements,
                            q.scaled_jacobian_min, q.condition_max, deviation, smooth_note);
  return out;
}

StageEnd mesh_hex_stage(RunState& s, const Progress& progress) {
  return adopt_hex(s, make_hex(s.p, s.labels, s.mesh_labels, surface_flow(s.p.device, s.ctx.get()), s.dir, s.write, progress));
}

HexBeside::HexBeside(const RunState& s) : started_(s.clock.seconds()) {
  if (flow_on_device(s.p.device, s.ctx.get())) {  // only the flow needs a device here
    ctx_ = open_device(s.p.device, nullptr);       // the main context already said which device and why
    if (!ctx_) fail(ErrorKind::Device, "no second device context for the hex stage");
  }
  // Off the device, the main context only tells surface_flow which CPU path to take.
  flow_ = surface_flow(s.p.device, ctx_ ? ctx_.get() : s.ctx.get());
  Progress progress;
  progress.cancel_requested = [this, cancel = s.hooks.cancel_requested] { return abandoned_.load() || (cancel && cancel()); };
  thread_ = std::jthread([this, &s, progress] {
    core::Stopwatch clock;
    try {
      result_ = make_hex(s.p, s.labels, s.mesh_labels, flow_, s.dir, s.write, progress);
    } catch (...) {
      error_ = std::current_exception();
    }
    seconds_ = clock.seconds();
  });
}

HexBeside::~HexBeside() { abandoned_ = true; }

StageEnd HexBeside::join(RunState& s) {
  thread_.join();
  if (error_) std::rethrow_exception(error_);
  StageEnd end = adopt_hex(s, std::move(result_));
  end.summary += " (beside the tet stages)";
  end.seconds = seconds_;
  end.overlapped = true;
  end.started = started_;
  return end;
}

}  // namespace hewmesh::pipeline::detail
