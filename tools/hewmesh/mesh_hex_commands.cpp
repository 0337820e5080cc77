#include "mesh_hex_commands.h"

#include <hewmesh/error.h>
#include <hewmesh/flow/smooth_hex_interfaces.h>
#include <hewmesh/gpu/context.h>
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/io/mesh_io.h>
#include <hewmesh/core/check_hex_mesh.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/mesh/mesh_hex_adaptive.h>
#include <hewmesh/mesh/mesh_hex_octree.h>
#include <hewmesh/core/hex_quality.h>
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/pipeline/command_reports.h>
#include <hewmesh/pipeline/mesh_postprocess.h>

#include <fmt/format.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "device.h"
#include "flow_options.h"
#include "terminal.h"

namespace hewmesh::tool {

using json = nlohmann::json;

void mesh_hex_command(const GlobalOptions& g, const LabelVolume& labels, const MeshHexOptions& o) {
  const core::Stopwatch clock;
  const auto format = io::mesh_format(o.out);  // refuse a bad extension before the work
  mesh::MeshHexParams p;
  p.pillow = o.pillow;
  p.contour.repair = o.repair;
  p.contour.mesh_background = o.mesh_background;
  p.contour.forbidden = o.forbidden;
  p.mass_centre_weight = o.mass_centre_weight;
  mesh::MeshHexReport r;
  mesh::MeshHexAdaptiveReport ar;
  mesh::MeshHexOctreeReport orp;
  const bool octree = o.adaptive && o.adaptive_scheme == "octree";
  json smooth;
  const flow::SmoothHexInterfacesParams sp = smooth_hex_params(o.flow);
  HexMesh m;
  try {
    if (octree) {
      mesh::MeshHexOctreeParams op;
      op.hex = p;
      op.levels = o.adaptive_levels;
      m = mesh::mesh_hex_octree(labels, op, &orp, interrupt_progress());
      r.contour = orp.contour;
      r.pillowing = orp.pillowing;
      r.move = orp.move;
      r.optimization = orp.optimization;
      r.quality = orp.quality;
      r.seconds = orp.seconds;
    } else if (o.adaptive) {
      mesh::MeshHexAdaptiveParams ap;
      ap.hex = p;
      ap.levels = o.adaptive_levels;
      m = mesh::mesh_hex_adaptive(labels, ap, &ar, interrupt_progress());
      r.contour = ar.contour;
      r.pillowing = ar.pillowing;
      r.move = ar.move;
      r.optimization = ar.optimization;
      r.quality = ar.quality;
      r.seconds = ar.seconds;
    } else if (sp.flow.flow != flow::FlowKind::None) {
      // Smoothed while meshing: the pillowed voxel interfaces' vertices go to their flow positions as
      // far as quality allows (mesh_hex_smoothed), instead of smoothing the finished mesh.
      const core::Stopwatch smoothing;
      const DeviceFlow device = open_surface_flow(g);
      flow::SmoothHexInterfacesReport sr;
      m = pipeline::mesh_hex_smoothed_on(device.flow, labels, p, sp, &r, &sr, interrupt_progress());
      smooth = pipeline::smooth_report_json(sr, smoothing.seconds());
    } else {
      m = mesh::mesh_hex(labels, p, &r, interrupt_progress());
    }
  } catch (const Error& e) {
    if (e.kind() != ErrorKind::InvalidInput) throw;
    fail(ErrorKind::InvalidInput, o.in + ": " + e.what());
  }
  if (interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");
  if (sp.flow.flow != flow::FlowKind::None && o.adaptive) {  // adaptive: the finished mesh is smoothed
    const core::Stopwatch smoothing;
    const DeviceFlow device = open_surface_flow(g);
    const flow::SmoothHexInterfacesReport sr = pipeline::smooth_hex_mesh(m, sp, device.flow, interrupt_progress());
    smooth = pipeline::smooth_report_json(sr, smoothing.seconds());
    r.quality = core::measure_hex_quality(m);
  }
  if (o.step > 1 && o.source) pipeline::use_source_voxels(r.contour.materials, *o.source);
  const auto chk = core::check_hex_mesh(m);
  if (!chk.ok()) fail(ErrorKind::Internal, pipeline::hex_check_failure(o.in, chk));
  const auto& q = r.quality;
  io::OutputSet outputs;  // the mesh and the report: both renamed into place at the end, or neither
  io::write_hex_mesh(m, o.out, format, o.write);
  const double seconds = clock.seconds();
  if (!o.report.empty()) {
    json j = pipeline::hex_quality_report_json(q);
    json mats = json::object();
    for (const auto& s : r.contour.materials) {
      double volume = 0;
      int64_t elements = 0;
      for (const auto& mv : q.materials)
        if (mv.material == s.material) volume = mv.volume, elements = mv.elements;
      mats[std::to_string(s.material)] = {{"elements", elements}, {"volume", volume}, {"voxels", s.voxels}, {"voxel_volume", s.voxel_volume}};
    }
    j["materials"] = mats;
    j["pillowed_faces"] = r.pillowing.pillowed_faces;
    j["doublets_before"] = r.pillowing.doublets_before;
    j["doublets_after"] = o.pillow ? r.pillowing.doublets_after : chk.doublets;
    j["repaired_voxels"] = r.contour.repaired_voxels;
    j["optimisation"] = {{"moves", r.optimization.moves},
                         {"passes", r.optimization.passes},
                         {"below_target_before", r.optimization.below_target_before},
                         {"below_target_after", r.optimization.below_target_after},
                         {"seconds", r.optimization.seconds}};
    j["seconds"] = seconds;
    j["mesh_seconds"] = r.seconds;
    j["input"] = o.in;
    j["output"] = o.out;
    j["type"] = "hex";
    j["step"] = o.step;
    j["pillow"] = o.pillow ? "on" : "off";
    if (octree)
      j["adaptive"] = {{"scheme", "octree"},
                       {"levels", o.adaptive_levels},
                       {"refined_cubes", orp.refined_cubes},
                       {"cube_size", orp.cube_size},
                       {"hexes_before_pillow", orp.hexes_before_pillow},
                       {"voxel_hexes", orp.voxel_hexes},
                       {"level_hexes", orp.level_hexes},
                       {"transition_hexes", orp.transition_hexes}};
    else if (o.adaptive)
      j["adaptive"] = {{"scheme", "sheets"},
                       {"levels", o.adaptive_levels},
                       {"refined_cubes", ar.refined_cubes},
                       {"cube_size", ar.cube_size},
                       {"hexes_before_pillow", ar.hexes_before_pillow},
                       {"voxel_hexes", ar.voxel_hexes}};
    if (!smooth.is_null()) j["smooth"] = smooth;
    j["check"] = pipeline::hex_check_report_json(chk);
    const std::string text = j.dump(2) + "\n";
    io::write_atomic(o.report, [&](std::ostream& os) { os << text; });
  }
  if (interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");
  outputs.commit();
  std::string vols;
  for (const auto& s : r.contour.materials)
    for (const auto& mv : q.materials)
      if (mv.material == s.material)
        vols += fmt::format(" {}:{:+.3f}%", s.material, s.voxel_volume > 0 ? 100 * (mv.volume - s.voxel_volume) / s.voxel_volume : 0.0);
  notice(g, fmt::format("{} -> {}: {} hexes, {} vertices, scaled Jacobian min {:.3f} mean {:.3f}, condition max {:.2f}, "
                        "{} inverted, volume vs voxels{}, {:.1f} s",
                        o.in, o.out, q.elements, q.vertices, q.scaled_jacobian_min, q.scaled_jacobian_mean, q.condition_max,
                        q.inverted, vols, seconds));
}

void quality_hex_command(const std::string& in, const HexMesh& m, bool as_json) {
  const auto q = core::measure_hex_quality(m);
  if (interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");  // nothing printed after a Ctrl-C
  if (as_json) {
    std::fputs((pipeline::hex_quality_report_json(q).dump(2) + "\n").c_str(), stdout);
    return;
  }
  std::string out = fmt::format("{}: {} vertices, {} hexes, {} inverted\n", in, q.vertices, q.elements, q.inverted);
  out += fmt::format("scaled Jacobian min {:.4f}, mean {:.4f}; condition number max {:.4f}, mean {:.4f}\n",
                     q.scaled_jacobian_min, q.scaled_jacobian_mean, q.condition_max, q.condition_mean);
  for (const auto& mm : q.materials) out += fmt::format("material {}: {} hexes, volume {:.6g} mm3\n", mm.material, mm.elements, mm.volume);
  out += "scaled Jacobian histogram (0..1):";
  for (auto c : q.scaled_jacobian_histogram) out += fmt::format(" {}", c);
  std::fputs((out + "\n").c_str(), stdout);
}

void check_hex_command(const std::string& in, const HexMesh& m, bool as_json) {
  const auto c = core::check_hex_mesh(m);
  if (as_json) std::fputs((pipeline::hex_check_report_json(c).dump(2) + "\n").c_str(), stdout);
  if (!c.ok()) fail(ErrorKind::InvalidInput, pipeline::hex_check_failure(in, c));
  if (!as_json)
    std::printf("%s: ok: %lld hexes, %lld vertices, %lld materials, %lld interface faces, %lld boundary faces, %lld doublets\n",
                in.c_str(), static_cast<long long>(c.hexes), static_cast<long long>(c.vertices),
                static_cast<long long>(c.materials), static_cast<long long>(c.interface_faces),
                static_cast<long long>(c.boundary_faces), static_cast<long long>(c.doublets));
}

}  // namespace hewmesh::tool
