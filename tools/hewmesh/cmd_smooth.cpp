// hewmesh smooth MESH -o OUT --flow gho|gho-iso|laplace|none [--steps N] [--dt X] [--report r.json]: GHO
// smoothing of a tet or hex mesh's material interfaces and outer boundary (engine/flow/smooth_interfaces.h,
// smooth_hex_interfaces.h), on the GPU when --device finds one (host/kernels/flow_gpu), with the interior
// relaxed so that no element inverts. The kind of mesh comes from the file (read_volume_mesh). The output is
// written only when no element is inverted; the report has per-material volumes before/after and their
// change, the interface vertices' RMS/max displacement, steps, seconds, kernel_seconds and inverted.
#include <hewmesh/flow/smooth_hex_interfaces.h>
#include <hewmesh/flow/smooth_interfaces.h>
#include <hewmesh/gpu/flow_gpu.h>
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/io/hex_mesh_io.h>
#include <hewmesh/mesh/read_tet_mesh.h>
#include <hewmesh/mesh/write_tet_mesh.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <memory>

#include "commands.h"
#include "device.h"
#include "terminal.h"

namespace hewmesh::tool {

namespace {

struct SmoothArgs {
  std::string in, out, flow = "gho", report;
  int steps = -1;  // -1: 100 for gho, 150 for gho-iso (the paper's settings)
  double dt = 0.02;
};

nlohmann::json report_json(const SmoothArgs& a, bool hex, std::size_t elements, const SmoothInterfacesReport& r,
                           double seconds) {
  nlohmann::json mats = nlohmann::json::object();
  for (const auto& [m, v0] : r.volume_before) {
    const double v1 = r.volume_after.count(m) ? r.volume_after.at(m) : 0.0;
    mats[std::to_string(m)] = {{"before", v0}, {"after", v1}, {"relative_change", v0 != 0 ? (v1 - v0) / v0 : 0.0}};
  }
  const GhoFlowReport& s = r.surface;
  return {{"input", a.in},
          {"output", a.out},
          {"type", hex ? "hex" : "tet"},
          {"elements", elements},
          {"device", s.device},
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

void run_smooth(const GlobalOptions& g, const SmoothArgs& a) {
  SmoothInterfacesParams p;
  p.flow.flow = parse_flow_kind(a.flow);
  p.flow.steps = a.steps >= 0 ? a.steps : (p.flow.flow == FlowKind::GhoIso ? 150 : 100);
  p.flow.dt = a.dt;
  mesh::VolumeMeshFile m = mesh::read_volume_mesh(a.in);
  const std::size_t elements = m.hexahedral ? m.hexes.hexes.size() : m.tets.tets.size();
  if (elements == 0) fail(ErrorKind::InvalidInput, a.in + ": no tetrahedra or hexahedra to smooth");
  std::unique_ptr<gpu::Context> ctx = open_device(g);
  gpu::Context* c = ctx.get();
  auto flow = [c](SurfaceMesh& s, const GhoFlowParams& fp) { return c ? gpu::smooth_surface_gpu(*c, s, fp) : smooth_surface(s, fp); };
  const auto t0 = std::chrono::steady_clock::now();
  const SmoothInterfacesReport r =
      m.hexahedral ? smooth_hex_interfaces_with(m.hexes, p, flow) : smooth_interfaces_with(m.tets, p, flow);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");
  const char* kind = m.hexahedral ? "hexes" : "tets";
  if (r.inverted != 0)
    fail(ErrorKind::Internal, fmt::format("internal error: smoothing left {} inverted {}; nothing written", r.inverted, kind));
  if (m.hexahedral)
    io::write_hex_mesh(m.hexes, a.out);
  else
    mesh::write_tet_mesh(m.tets, a.out);
  if (!a.report.empty()) {
    const std::string text = report_json(a, m.hexahedral, elements, r, seconds).dump(2) + "\n";
    io::write_atomic(a.report, [&](std::ostream& os) { os << text; });
  }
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
  cmd->add_option("--flow", a->flow, "gho (anisotropic), gho-iso (chi = 1), laplace (umbrella, shrinks) or none")
      ->check(CLI::IsMember({"gho", "gho-iso", "laplace", "none"}));
  cmd->add_option("--steps", a->steps, "flow steps (default 100 for gho, 150 for gho-iso)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--dt", a->dt, "step in units of the mean edge length^5 (default 0.02)")->check(CLI::PositiveNumber);
  cmd->add_option("--report", a->report,
                  "write a JSON report (per-material volumes, displacements, steps, seconds, kernel_seconds, inverted)");
  cmd->callback([&g, a] { run_smooth(g, *a); });
}

}  // namespace hewmesh::tool
