// hewmesh bench gho LABELS [--mesh-step S] [--merge brainweb] [--keep L,..] [--crop x0:x1,y0:y1,z0:z1] [--steps N]
// [--flow gho|gho-iso] [--mesh tet,hex] [--workgroup W]:
// the GHO interface flow at brain scale. The labels are merged (--merge), reduced to the --keep labels
// (others become background), cropped to a voxel box of the input (--crop, half-open ranges; sizes the mesh,
// e.g. to a target element count), downsampled (--mesh-step, majority vote, as
// `hewmesh run` does), meshed by dual contouring (tets) and mesh_hex (hexes, pillowed), and each mesh's
// interfaces are smoothed for N steps on --device (GPU kernels, else the CPU reference), the interior
// following. Meshing is not timed. One JSON line per mesh: elements, interface size, seconds (whole
// smoothing) and its phases (extract, flow setup, flow steps, interior), kernel_seconds, sub-steps,
// per-material volume change and inverted elements, and cpu_seconds (user + system of the process during the
// smoothing, device threads included). Never passes or fails on a time.
#include <hewmesh/error.h>
#include <hewmesh/flow/gho_flow_float.h>
#include <hewmesh/flow/gho_kernels.h>
#include <hewmesh/flow/smooth_hex_interfaces.h>
#include <hewmesh/flow/smooth_interfaces.h>
#include <hewmesh/gpu/flow_gpu.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/mesh/downsample_labels.h>
#include <hewmesh/mesh/dual_contour_tet.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/pipeline/device_policy.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <sys/resource.h>

#include "commands.h"
#include "device.h"
#include "volume_options.h"

namespace hewmesh::tool {

namespace {

struct GhoBenchOptions {
  std::string labels;
  io::ReadOptions read;
  int mesh_step = 3;
  std::string merge = "none";
  std::string flow = "gho";
  int steps = -1;
  std::string meshes = "tet,hex";
  int max_substeps = flow::GhoFlowParams{}.max_substeps;
  double cfl_safety = flow::GhoFlowParams{}.cfl_safety;
  std::string scale_stiff = flow::GhoFlowParams{}.scale_stiff ? "on" : "off";
  std::vector<int> keep;  // labels kept after --merge (empty: all)
  std::string crop;       // "x0:x1,y0:y1,z0:z1" voxel ranges of the input (empty: whole volume)
  uint32_t workgroup = 64;
  uint32_t sort_chunk = 1024;
};

// The half-open voxel box "x0:x1,y0:y1,z0:z1" of `in` (clamped to it), with its world transform kept.
LabelVolume crop_labels(const LabelVolume& in, const std::string& box) {
  std::array<int64_t, 3> lo{}, hi{};
  if (std::sscanf(box.c_str(), "%ld:%ld,%ld:%ld,%ld:%ld", &lo[0], &hi[0], &lo[1], &hi[1], &lo[2], &hi[2]) != 6)
    fail(ErrorKind::InvalidInput, "--crop must be x0:x1,y0:y1,z0:z1 (voxel ranges, half open)");
  for (int d = 0; d < 3; ++d) {
    lo[d] = std::clamp<int64_t>(lo[d], 0, in.grid.dims[d]);
    hi[d] = std::clamp<int64_t>(hi[d], lo[d], in.grid.dims[d]);
    if (hi[d] == lo[d]) fail(ErrorKind::InvalidInput, "--crop: empty range on axis " + std::to_string(d));
  }
  Grid g = in.grid;
  g.dims = {hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]};
  g.voxel_to_world.col(3).head<3>() = in.grid.to_world(double(lo[0]), double(lo[1]), double(lo[2]));
  LabelVolume out(g);
  for (int64_t z = 0; z < g.dims[2]; ++z)
    for (int64_t y = 0; y < g.dims[1]; ++y)
      for (int64_t x = 0; x < g.dims[0]; ++x) out.at(x, y, z) = in.at(x + lo[0], y + lo[1], z + lo[2]);
  return out;
}

// User + system CPU seconds of this process so far (lavapipe's worker threads included): next to the wall
// time, what a smoothing costs when the machine is shared.
double process_cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// BrainWeb crisp labels -> CSF 1, GM 2 (grey + glial), WM 3, everything else background.
uint16_t merge_brainweb(uint16_t l) { return l == 1 ? 1 : (l == 2 || l == 8) ? 2 : l == 3 ? 3 : 0; }

nlohmann::json report_json(const flow::InterfaceSmoothingReport& r, std::size_t reverted, const std::string& device) {
  nlohmann::json mats = nlohmann::json::object();
  for (const auto& [m, v0] : r.volume_before) {
    const double v1 = r.volume_after.count(m) ? r.volume_after.at(m) : 0.0;
    mats[std::to_string(m)] = {{"before", v0}, {"after", v1}, {"relative_change", v0 != 0 ? (v1 - v0) / v0 : 0.0}};
  }
  const flow::GhoFlowReport& s = r.surface;
  return {{"device", device},
          {"flow", to_string(s.flow)},
          {"steps", s.steps},
          {"substeps", s.substeps},
          {"cfl_limited_steps", s.cfl_limited_steps},
          {"scaled_vertices", s.scaled_vertices},
          {"interface_vertices", s.free_vertices + s.fixed_vertices},
          {"fixed_vertices", s.fixed_vertices},
          {"seconds", r.seconds},
          {"extract_seconds", r.extract_seconds},
          {"flow_setup_seconds", s.setup_seconds},
          {"flow_seconds", s.seconds},
          {"kernel_seconds", s.kernel_seconds},
          {"kernel_breakdown", s.kernel_breakdown},
          {"interior_seconds", r.interior_seconds},
          {"rms_displacement", s.rms_displacement},
          {"max_displacement", s.max_displacement},
          {"interior_moves", r.interior_moves},
          {"pulled_back", r.pulled_back},
          {"reverted", reverted},
          {"volume_restored", r.volume_restored},
          {"volume", mats},
          {"max_relative_volume_change", r.max_relative_volume_change()},
          {"inverted", r.inverted}};
}

// Percentiles of the per-vertex rate bounds (gho_vertex_rate) of a surface before the flow, with the
// sub-steps per step each would need: what sets the cost of a step (see stiff_scale in gho_flow.h).
nlohmann::json rate_profile(const SurfaceMesh& in, const flow::GhoFlowParams& p) {
  const flow::FlowFrame frame = flow::flow_frame(in);
  std::vector<Eigen::Vector3d> y(in.vertices.size());
  for (std::size_t i = 0; i < y.size(); ++i) y[i] = (in.vertices[i] - frame.origin) / frame.scale;
  const flow::SurfaceTopology topo = flow::build_surface_topology(in);
  const std::vector<double> chi = flow::flow_weights(in, topo, p, nullptr);
  const auto geo = flow::gho_vertex_pass(y, in, topo);
  const auto faces = flow::gho_face_pass(y, in, geo, chi);
  std::vector<double> rates;
  for (double r : flow::gho_vertex_rates(in, topo, geo, faces))
    if (r > 0) rates.push_back(r);
  std::sort(rates.begin(), rates.end());
  nlohmann::json j = nlohmann::json::object();
  if (rates.empty()) return j;
  for (double q : {0.5, 0.9, 0.99, 0.999, 1.0}) {
    const double r = rates[std::min(rates.size() - 1, static_cast<std::size_t>(q * double(rates.size())))];
    j[fmt::format("p{}", q * 100)] = {{"rate", r}, {"substeps", std::ceil(p.dt * r / (2.0 * p.cfl_safety))}};
  }
  return j;
}

void bench_gho(const GlobalOptions& g, const GhoBenchOptions& o) {
  if (o.mesh_step < 1) fail(ErrorKind::InvalidInput, "--mesh-step must be at least 1");
  flow::SmoothInterfacesParams p;
  p.flow.flow = flow::parse_flow_kind(o.flow);
  p.flow.steps = o.steps >= 0 ? o.steps : (p.flow.flow == flow::FlowKind::GhoIso ? 150 : 100);
  p.flow.max_substeps = o.max_substeps;
  p.flow.cfl_safety = o.cfl_safety;
  p.flow.scale_stiff = o.scale_stiff == "on";
  LabelVolume labels = io::read_labels(o.labels, o.read);
  if (o.merge == "brainweb")
    for (auto& l : labels.data) l = merge_brainweb(l);
  if (!o.keep.empty())
    for (auto& l : labels.data)
      if (std::find(o.keep.begin(), o.keep.end(), int(l)) == o.keep.end()) l = 0;
  if (!o.crop.empty()) labels = crop_labels(labels, o.crop);
  const LabelVolume grid = mesh::downsample_labels(labels, o.mesh_step);
  auto ctx = open_device(g);
  gpu::Context* c = ctx.get();
  const std::string device = pipeline::device_label(c);
  // The run's policy (pipeline/device_policy.h: surface_flow), with this bench's workgroup and vertex order on the device.
  const flow::SurfaceFlowFn policy = pipeline::surface_flow(device_choice(g), c);
  const bool on_device = pipeline::flow_on_device(device_choice(g), c);
  auto flow = [c, &o, &policy, on_device](SurfaceMesh& s, const flow::GhoFlowParams& fp, const Progress& pr) {
    if (on_device) return gpu::smooth_surface_gpu(*c, s, fp, o.workgroup, o.sort_chunk, pr);
    return c ? flow::smooth_surface_float(s, fp, o.sort_chunk, pr) : policy(s, fp, pr);
  };
  const nlohmann::json common = {{"bench", "gho"},       {"labels", o.labels}, {"max_substeps", o.max_substeps},
                                 {"cfl_safety", o.cfl_safety}, {"scale_stiff", o.scale_stiff},
                                 {"merge", o.merge},     {"mesh_step", o.mesh_step}, {"keep", o.keep},
                                 {"crop", o.crop},       {"workgroup", o.workgroup}, {"sort_chunk", o.sort_chunk},
                                 {"grid", grid.grid.dims}};
  if (o.meshes.find("tet") != std::string::npos) {
    TetMesh m = mesh::dual_contour_tet(grid);
    const nlohmann::json rates = rate_profile(flow::extract_interfaces(m).surface, p.flow);
    const double cpu0 = process_cpu_seconds();
    const flow::SmoothInterfacesReport r = flow::smooth_interfaces_with(m, p, flow);
    nlohmann::json j = common;
    j["cpu_seconds"] = process_cpu_seconds() - cpu0;
    j["mesh"] = "tet";
    j["rate_profile"] = rates;
    j["elements"] = m.tets.size();
    j["vertices"] = m.vertices.size();
    j.update(report_json(r, r.reverted, device));
    std::printf("%s\n", j.dump().c_str());
    std::fflush(stdout);
  }
  if (o.meshes.find("hex") != std::string::npos) {
    HexMesh h = mesh::mesh_hex(grid);
    const nlohmann::json rates = rate_profile(flow::extract_hex_interfaces(h).surface, p.flow);
    const double cpu0 = process_cpu_seconds();
    flow::SmoothHexInterfacesParams hp;
    hp.flow = p.flow;
    const flow::SmoothHexInterfacesReport r = flow::smooth_hex_interfaces_with(h, hp, flow);
    nlohmann::json j = common;
    j["cpu_seconds"] = process_cpu_seconds() - cpu0;
    j["mesh"] = "hex";
    j["rate_profile"] = rates;
    j["elements"] = h.hexes.size();
    j["vertices"] = h.vertices.size();
    j.update(report_json(r, 0, device));
    std::printf("%s\n", j.dump().c_str());
  }
}

}  // namespace

void register_bench_gho(CLI::App& bench, GlobalOptions& g) {
  auto o = std::make_shared<GhoBenchOptions>();
  auto* cmd = bench.add_subcommand("gho", "GHO interface smoothing of brain-scale tet and hex meshes: time, volumes, inverted");
  cmd->add_option("LABELS", o->labels, "label volume (.nii.gz, or raw with --dims)")->required();
  add_read_options(cmd, o->read);
  cmd->add_option("--mesh-step", o->mesh_step, "mesh a grid this many voxels coarser (majority vote)")->capture_default_str();
  cmd->add_option("--merge", o->merge, "none, or brainweb (CSF 1, GM+glial 2, WM 3, rest 0)")
      ->check(CLI::IsMember({"none", "brainweb"}))
      ->capture_default_str();
  cmd->add_option("--keep", o->keep, "labels kept after --merge, the rest become background (default all)")->delimiter(',');
  cmd->add_option("--crop", o->crop, "mesh only the voxel box x0:x1,y0:y1,z0:z1 of the input (half-open, input voxels)");
  cmd->add_option("--workgroup", o->workgroup, "GPU workgroup size of the flow kernels (power of two, >= 16)")->capture_default_str();
  cmd->add_option("--sort-chunk", o->sort_chunk, "GPU vertex order: sort by freedom and valence within runs of this many (0 off)")
      ->capture_default_str();
  cmd->add_option("--flow", o->flow, "gho or gho-iso")->check(CLI::IsMember({"gho", "gho-iso", "laplace", "none"}))->capture_default_str();
  cmd->add_option("--steps", o->steps, "flow steps (default 100 for gho, 150 for gho-iso)");
  cmd->add_option("--mesh", o->meshes, "tet, hex or tet,hex")->capture_default_str();
  cmd->add_option("--max-substeps", o->max_substeps, "sub-steps per step at most (stiff vertices are slowed beyond)")->capture_default_str();
  cmd->add_option("--scale-stiff", o->scale_stiff, "on: slow the stiff vertices when max-substeps binds; off: shorten the step")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_option("--cfl-safety", o->cfl_safety, "sub-step = safety * 2 / rate bound")->capture_default_str();
  cmd->callback([&g, o] { bench_gho(g, *o); });
}

}  // namespace hewmesh::tool
