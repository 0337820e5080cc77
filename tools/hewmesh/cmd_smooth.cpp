// hewmesh smooth MESH -o OUT --flow gho|gho-iso|laplace|none [--steps N] [--dt X]: GHO smoothing of a tet
// mesh's material interfaces and outer boundary (engine/flow/smooth_interfaces.h), on the GPU when
// --device finds one (host/kernels/flow_gpu), with the interior relaxed so that no tet inverts.
#include <hewmesh/flow/smooth_interfaces.h>
#include <hewmesh/gpu/flow_gpu.h>
#include <hewmesh/mesh/read_tet_mesh.h>
#include <hewmesh/mesh/write_tet_mesh.h>

#include <fmt/format.h>

#include <memory>

#include "commands.h"
#include "device.h"
#include "terminal.h"

namespace hewmesh::tool {

namespace {

struct SmoothArgs {
  std::string in, out, flow = "gho";
  int steps = -1;  // -1: 100 for gho, 150 for gho-iso (the paper's settings)
  double dt = 0.02;
};

void run_smooth(const GlobalOptions& g, const SmoothArgs& a) {
  SmoothInterfacesParams p;
  p.flow.flow = parse_flow_kind(a.flow);
  p.flow.steps = a.steps >= 0 ? a.steps : (p.flow.flow == FlowKind::GhoIso ? 150 : 100);
  p.flow.dt = a.dt;
  TetMesh m = mesh::read_tet_mesh(a.in);
  std::unique_ptr<gpu::Context> ctx = open_device(g);
  gpu::Context* c = ctx.get();
  const SmoothInterfacesReport r = smooth_interfaces_with(m, p, [c](SurfaceMesh& s, const GhoFlowParams& fp) {
    return c ? gpu::smooth_surface_gpu(*c, s, fp) : smooth_surface(s, fp);
  });
  if (interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");
  if (r.inverted != 0)
    fail(ErrorKind::Internal, fmt::format("internal error: smoothing left {} inverted tets; nothing written", r.inverted));
  mesh::write_tet_mesh(m, a.out);
  notice(g, fmt::format("{} -> {}: flow {}, {} steps ({} sub-steps) on {}, {:.2f} s ({:.2f} s in kernels)", a.in, a.out,
                        to_string(r.surface.flow), r.surface.steps, r.surface.substeps, r.surface.device,
                        r.surface.seconds, r.surface.kernel_seconds));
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
  auto* cmd = app.add_subcommand("smooth", "Smooth a tet mesh's material interfaces by the GHO flow (volume and feature preserving)");
  cmd->add_option("MESH", a->in, "input tet mesh (.vtu, .mesh)")->required();
  cmd->add_option("-o,--output", a->out, "output tet mesh; format from the extension")->required();
  cmd->add_option("--flow", a->flow, "gho (anisotropic), gho-iso (chi = 1), laplace (umbrella, shrinks) or none")
      ->check(CLI::IsMember({"gho", "gho-iso", "laplace", "none"}));
  cmd->add_option("--steps", a->steps, "flow steps (default 100 for gho, 150 for gho-iso)");
  cmd->add_option("--dt", a->dt, "step in units of the mean edge length^5 (default 0.02)");
  cmd->callback([&g, a] { run_smooth(g, *a); });
}

}  // namespace hewmesh::tool
