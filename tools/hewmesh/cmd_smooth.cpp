// hewmesh smooth MESH -o OUT --flow gho|gho-iso|laplace|none [--steps N] [--dt X] [--report r.json]: GHO
// smoothing of a tet or hex mesh's material interfaces and outer boundary (engine/flow/smooth_interfaces.h,
// smooth_hex_interfaces.h), on the GPU when --device finds one (host/kernels/flow_gpu), with the interior
// relaxed so that no element inverts. The kind of mesh comes from the file (read_volume_mesh). The output is
// written only when no element is inverted; the report has per-material volumes before/after and their
// change, the interface vertices' RMS/max displacement, steps, seconds, kernel_seconds and inverted.
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/io/mesh_io.h>
#include <hewmesh/pipeline/mesh_postprocess.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "device.h"
#include "flow_options.h"
#include "terminal.h"

namespace hewmesh::tool {

namespace {

struct SmoothArgs {
  std::string in, out, report;
  FlowOptions flow;
};

void run_smooth(const GlobalOptions& g, const SmoothArgs& a) {
  check_flow_options(a.flow);
  io::VolumeMeshFile m = io::read_volume_mesh(a.in);
  const std::size_t elements = m.hexahedral ? m.hexes.hexes.size() : m.tets.tets.size();
  if (elements == 0) fail(ErrorKind::InvalidInput, a.in + ": no tetrahedra or hexahedra to smooth");
  const core::Stopwatch clock;
  const DeviceFlow device = open_surface_flow(g);
  flow::SmoothHexInterfacesReport hex_report;
  flow::SmoothInterfacesReport tet_report;
  if (m.hexahedral) hex_report = pipeline::smooth_hex_mesh(m.hexes, smooth_hex_params(a.flow), device.flow, interrupt_progress());
  else tet_report = pipeline::smooth_tet_mesh(m.tets, smooth_params(a.flow), device.flow, interrupt_progress());
  const flow::InterfaceSmoothingReport& r = m.hexahedral ? static_cast<const flow::InterfaceSmoothingReport&>(hex_report) : tet_report;
  const double seconds = clock.seconds();
  const char* kind = m.hexahedral ? "hexes" : "tets";
  if (interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");
  io::OutputSet outputs;  // the mesh and the report: both renamed into place at the end, or neither
  if (m.hexahedral)
    io::write_hex_mesh(m.hexes, a.out);
  else
    io::write_tet_mesh(m.tets, a.out);
  if (!a.report.empty()) {
    nlohmann::json j = {{"input", a.in}, {"output", a.out}, {"type", m.hexahedral ? "hex" : "tet"}, {"elements", elements}};
    j.update(m.hexahedral ? pipeline::smooth_report_json(hex_report, seconds) : pipeline::smooth_report_json(tet_report, seconds));
    const std::string text = j.dump(2) + "\n";
    io::write_atomic(a.report, [&](std::ostream& os) { os << text; });
  }
  if (interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");
  outputs.commit();
  notice(g, fmt::format("{} -> {}: {} {}, flow {}, {} steps ({} sub-steps) on {}, {:.2f} s ({:.2f} s flow, {:.2f} s in kernels)",
                        a.in, a.out, elements, kind, to_string(r.surface.flow), r.surface.steps, r.surface.substeps,
                        r.surface.device, seconds, r.surface.seconds, r.surface.kernel_seconds));
  notice(g, fmt::format("  interface vertices {} ({} fixed on junctions), displacement rms {:.4g} max {:.4g} mm, inverted {}",
                        r.surface.free_vertices + r.surface.fixed_vertices, r.surface.fixed_vertices,
                        r.surface.rms_displacement, r.surface.max_displacement, r.inverted));
  for (const auto& [mat, v0] : r.volume_before) {
    const double v1 = r.volume_after.count(mat) ? r.volume_after.at(mat) : 0.0;
    notice(g, fmt::format("  material {}: volume {:.6g} -> {:.6g} mm3 ({:+.3f}%)", mat, v0, v1, v0 != 0 ? 100 * (v1 - v0) / v0 : 0.0));
  }
}

}  // namespace

void register_smooth(CLI::App& app, GlobalOptions& g) {
  auto a = std::make_shared<SmoothArgs>();
  auto* cmd = app.add_subcommand("smooth", "Smooth a tet or hex mesh's material interfaces by the GHO flow (volume and feature preserving)");
  cmd->add_option("MESH", a->in, "input tet or hex mesh (.vtu, .mesh)")->required();
  cmd->add_option("-o,--output", a->out, "output mesh of the same kind; format from the extension")->required();
  add_flow_options(cmd, a->flow, "gho");
  cmd->add_option("--report", a->report,
                  "write a JSON report (per-material volumes, displacements, steps, seconds, kernel_seconds, inverted)");
  cmd->callback([&g, a] { run_smooth(g, *a); });
}

}  // namespace hewmesh::tool
