// segment, mesh_tet, mesh_hex: the engine calls of hewmesh segment and hewmesh mesh [--type hex]
// (tools/hewmesh/cmd_segment.cpp, cmd_mesh.cpp, mesh_hex_commands.cpp) with the same parameters, the
// same checks before anything is returned and the same report keys, on arrays instead of files.
#include <hewmesh/core/check_hex_mesh.h>
#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/core/hex_quality.h>
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/core/tet_quality.h>
#include <hewmesh/error.h>
#include <hewmesh/gpu/segment_gpu.h>
#include <hewmesh/mesh/dual_contour_tet.h>
#include <hewmesh/mesh/dual_contour_tet_adaptive.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/mesh/mesh_hex_adaptive.h>
#include <hewmesh/mesh/mesh_hex_octree.h>
#include <hewmesh/mesh/tissue_sizes.h>
#include <hewmesh/pipeline/command_reports.h>
#include <hewmesh/pipeline/device_policy.h>
#include <hewmesh/io/ome_zarr.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/pipeline/mesh_postprocess.h>
#include <hewmesh/pipeline/streamed_segmentation.h>
#include <hewmesh/quality/improve_tet_mesh.h>
#include <hewmesh/segment/cvt_input.h>
#include <hewmesh/segment/segment.h>

#include <fmt/format.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <memory>

#include "args.h"
#include "arrays.h"
#include "bindings.h"
#include "json_object.h"

namespace hewmesh::python {

namespace {

using json = nlohmann::json;

struct SegmentArgs {
  int classes = 4, omega = 1, max_iter = 50;
  std::string method, init;
  std::optional<double> lambda, lambda_noise;
  std::optional<uint64_t> seed;
  std::optional<int> random_candidates, bias_degree, bias_strong_degree, bias_iterations;
  std::string bias = "auto";
  bool interior_centroids = true;
};

// hewmesh segment's to_params.
segment::SegmentParams segment_params(const SegmentArgs& o) {
  segment::SegmentParams p;
  p.method = segment::parse_segment_method(o.method);
  p.classes = o.classes;
  p.lambda = o.lambda;
  p.omega = o.omega;
  p.max_iterations = o.max_iter;
  p.bias = o.bias != "off";
  p.bias_select = o.bias == "auto";
  p.interior_centroids = o.interior_centroids;
  if (o.lambda_noise) {
    p.lambda_noise_scale = *o.lambda_noise;
    if (*o.lambda_noise == 0) p.lambda_noise_scale_no_bias = 0;
  }
  if (o.bias_degree) p.bias_degree = *o.bias_degree;
  if (o.bias_strong_degree) p.bias_strong_degree = *o.bias_strong_degree;
  if (o.bias_iterations) p.bias_iterations = *o.bias_iterations;
  if (o.random_candidates) p.random_candidates = *o.random_candidates;
  if (o.seed) {
    p.seed = *o.seed;
    p.init = segment::SegmentInit::Random;
  }
  if (!o.init.empty()) p.init = segment::parse_segment_init(o.init);
  segment::validate_segment_params(p);
  return p;
}

py::tuple segment(const py::tuple& image, const py::object& mask, const SegmentArgs& args, const std::string& device,
                  const py::object& progress) {
  LongCall call(progress);
  segment::SegmentParams p = segment_params(args);
  const gpu::DeviceChoice choice = device_arg(device);
  const Volume img = volume_arg(image, "image");
  std::unique_ptr<LabelVolume> m;
  if (!mask.is_none()) {
    m = std::make_unique<LabelVolume>(labels_arg(mask.cast<py::tuple>(), "mask"));
    if (m->grid.dims != img.grid.dims) fail(ErrorKind::InvalidInput, "mask: mask dimensions differ from image");
  }
  p.progress = [&call, &p](const segment::SegmentIteration& it) {
    call.update("segment", std::min(1.0, double(it.iteration) / p.max_iterations),
                fmt::format("iteration {:3d}  energy {:.6g}  relative change {:.3e}  changed {}  ({:.2f} s)", it.iteration,
                            it.energy, it.relative_change, it.changed, it.seconds));
    if (call.cancel_requested())
      fail(ErrorKind::Cancelled, fmt::format("interrupted after iteration {} of at most {}", it.iteration, p.max_iterations));
  };
  segment::SegmentResult r = call.run([&] {
    const auto ctx = open_device(choice, call);
    gpu::Context* dev = pipeline::segmentation_device(choice, ctx.get());
    return dev ? gpu::segment_volume_gpu(*dev, img, m.get(), p) : segment::segment_volume(img, m.get(), p);
  });
  return py::make_tuple(labels_result(std::move(r.labels)), to_python(pipeline::segment_report_json(r.report)));
}

// hewmesh segment STORE.zarr -o LABELS.zarr [--memory-limit B] [--stream]: streamed past the limit
// (pipeline/streamed_segmentation.h), else in memory, on the CPU; the labels are written to `output`
// and the report returned.
py::object segment_store(const std::string& input, const std::string& output, const SegmentArgs& args, uint64_t memory_limit,
                         bool stream, int sweeps, const py::object& progress) {
  LongCall call(progress);
  segment::SegmentParams p = segment_params(args);
  std::filesystem::path store, out_store;
  std::string group, out_group;
  if (!io::split_zarr_path(input, store, group)) fail(ErrorKind::InvalidInput, "input: " + input + " is not an OME-Zarr store (.zarr)");
  if (!io::split_zarr_path(output, out_store, out_group))
    fail(ErrorKind::InvalidInput, "output: " + output + " is not an OME-Zarr store (.zarr)");
  const uint64_t limit = memory_limit ? memory_limit : io::available_memory();
  const json report = call.run([&] {
    const io::OmeImage img = io::open_ome_zarr(store, group);
    if (!stream && pipeline::in_memory_segment_bytes(img.grid(0).voxel_count()) <= limit) {
      p.progress = [&call](const segment::SegmentIteration& it) {
        if (call.cancel_requested()) fail(ErrorKind::Cancelled, fmt::format("interrupted after iteration {}", it.iteration));
      };
      segment::SegmentResult r = segment::segment_volume(io::read_volume(input), nullptr, p);
      io::write_labels(r.labels, output);
      return pipeline::segment_report_json(r.report);
    }
    pipeline::StreamedSegmentParams sp;
    sp.segment = p;
    sp.memory_limit = limit;
    sp.sweeps = sweeps;
    sp.progress = [&call](double fraction, const std::string& line) {
      call.update("segment", fraction, line);
      if (call.cancel_requested()) fail(ErrorKind::Cancelled, "interrupted: " + line);
    };
    return pipeline::streamed_segment_report_json(pipeline::segment_streamed(img, output, sp));
  });
  return to_python(report);
}

// The labels as the engine meshes them: InvalidInput errors name the argument, as the CLI names the file.
template <class F>
auto naming_input(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const Error& e) {
    if (e.kind() != ErrorKind::InvalidInput) throw;
    fail(ErrorKind::InvalidInput, std::string("labels: ") + e.what());
  }
}

struct TetArgs {
  int step = 1, max_level = 5;
  bool adaptive = false, mesh_background = false, improve = false;
  double mass_centre = 0;
  std::string flow = "none";
  std::optional<int> steps;
  double dt = 0.02;
  std::string size;  // --size: per-tissue leaf sizes of the adaptive mesh (label numbers and default)
};

// The smoothing and improvement after meshing (hewmesh mesh --flow/--improve) and their report sections.
json tet_post(TetMesh& m, const TetArgs& a, gpu::DeviceChoice choice, LongCall& call) {
  json post = json::object();
  const flow::SmoothInterfacesParams sp = flow_arg(a.flow, a.steps, a.dt);
  if (sp.flow.flow != flow::FlowKind::None) {
    const core::Stopwatch smoothing;
    const DeviceFlow device = open_surface_flow(choice, call);
    const flow::SmoothInterfacesReport sr =
        call.call_stage("smooth", [&](const Progress& pr) { return pipeline::smooth_tet_mesh(m, sp, device.flow, pr); });
    post["smooth"] = pipeline::smooth_report_json(sr, smoothing.seconds());
    post["raw"] = pipeline::tet_quality_report_json(core::measure_tet_quality(m));
  }
  if (a.improve) {
    if (!post.contains("raw")) post["raw"] = pipeline::tet_quality_report_json(core::measure_tet_quality(m));
    quality::ImproveTetMeshReport ir;
    m = call.call_stage("improve", [&](const Progress&) { return quality::improve_tet_mesh(m, {}, &ir); });
    post["improve"] = pipeline::improve_report_json(ir);
  }
  return post;
}

json tet_report(const TetArgs& a, const mesh::DualContourTetReport& dc, const core::TetQualityReport& q,
                const core::TetMeshCheckReport& chk, json post, double seconds) {
  json r = pipeline::tet_quality_report_json(q);
  json mats = json::object();
  for (const auto& s : dc.materials) {
    int64_t elements = s.elements;
    double volume = s.volume;
    for (const auto& mq : q.materials)
      if (mq.material == s.material) elements = mq.elements, volume = mq.volume;
    mats[std::to_string(s.material)] = {{"elements", elements}, {"volume", volume}, {"voxels", s.voxels}, {"voxel_volume", s.voxel_volume}};
  }
  r["materials"] = mats;
  r.update(post);
  r["seconds"] = seconds;
  r["mesh_seconds"] = dc.seconds;
  r["type"] = "tet";
  r["step"] = a.step;
  r["bridged_faces"] = dc.bridged_faces;
  r["cored_cells"] = dc.cored_cells;
  r["lifted_corners"] = dc.lifted_corners;
  r["relaxed_cells"] = dc.relaxed_cells;
  r["recentred_cells"] = dc.recentred_cells;
  if (a.adaptive)
    r["adaptive"] = {{"max_level", a.max_level},       {"cells_per_level", dc.cells_per_level},
                     {"kuhn_cells", dc.kuhn_cells},    {"coned_cells", dc.coned_cells},
                     {"dc_voxels", dc.dc_voxels},      {"dc_tets", dc.dc_tets},
                     {"cored_tets", dc.cored_tets},    {"corner_coned_cells", dc.corner_coned_cells},
                     {"tets_per_level", dc.tets_per_level},
                     {"sizes", pipeline::tissue_sizes_json(dc.tissue_sizes, {})}};
  if (a.adaptive && !a.size.empty()) r["adaptive"]["size"] = a.size;
  r["check"] = pipeline::tet_check_report_json(chk);
  return r;
}

py::tuple mesh_tet(const py::tuple& labels_in, const TetArgs& a, const std::string& device, const py::object& progress) {
  LongCall call(progress);
  check_range("--step", a.step, 1, 16);
  check_range("--max-level", a.max_level, 0, 12);
  check_range("--mass-centre", a.mass_centre, 0.0, 1.0);
  const gpu::DeviceChoice choice = device_arg(device);
  flow_arg(a.flow, a.steps, a.dt);  // refuse bad flow options before the work
  if (!a.size.empty() && !a.adaptive) fail(ErrorKind::InvalidInput, "size: per-tissue sizes need adaptive=True");
  const mesh::TissueSizes sizes = a.size.empty() ? mesh::TissueSizes{} : mesh::parse_tissue_sizes(a.size);
  const LabelVolume input = labels_arg(labels_in, "labels");
  json report;
  TetMesh m = call.run([&] {
    const core::Stopwatch clock;
    const LabelVolume labels = pipeline::meshing_grid(input, a.step);
    mesh::DualContourTetReport dc;
    mesh::DualContourTetParams dp;
    dp.mesh_background = a.mesh_background;
    dp.mass_centre_weight = a.mass_centre;
    TetMesh mesh = call.call_stage("mesh_tet", [&](const Progress&) {
      return naming_input([&] {
        return a.adaptive ? mesh::dual_contour_tet_adaptive(labels, {dp, a.max_level, sizes}, &dc) : mesh::dual_contour_tet(labels, dp, &dc);
      });
    });
    if (a.step > 1) pipeline::use_source_voxels(dc.materials, input);
    auto chk = core::check_tet_mesh(mesh);
    if (!chk.ok()) fail(ErrorKind::Internal, pipeline::tet_check_failure("labels", chk));
    json post = tet_post(mesh, a, choice, call);
    if (!post.empty()) {
      chk = core::check_tet_mesh(mesh);
      if (!chk.ok()) fail(ErrorKind::Internal, pipeline::tet_check_failure("labels after smoothing/improvement", chk));
      pipeline::require_embedded(mesh, "labels after smoothing/improvement");
    }
    report = tet_report(a, dc, core::measure_tet_quality(mesh), chk, std::move(post), clock.seconds());
    return mesh;
  });
  return py::make_tuple(tet_mesh_arrays(std::move(m)), to_python(report));
}

struct HexArgs {
  int step = 1;
  bool pillow = true, repair = true, mesh_background = false, adaptive = false;
  double hex_mass_centre = 0.25;
  std::string adaptive_scheme = "octree";
  std::optional<int> max_level;
  std::string flow = "none";
  std::optional<int> steps;
  double dt = 0.02;
};

// hewmesh mesh --type hex: the mesher by scheme, smoothed while meshing (uniform) or after (adaptive).
HexMesh hex_meshing(const LabelVolume& labels, const HexArgs& a, gpu::DeviceChoice choice, LongCall& call, mesh::MeshHexReport& r,
                    json& adaptive, json& smooth) {
  mesh::MeshHexParams p;
  p.pillow = a.pillow;
  p.contour.repair = a.repair;
  p.contour.mesh_background = a.mesh_background;
  p.mass_centre_weight = a.hex_mass_centre;
  const bool octree = a.adaptive_scheme == "octree";
  const int levels = a.max_level ? *a.max_level : (octree ? 3 : 2);
  flow::SmoothHexInterfacesParams sp;
  sp.flow = flow_arg(a.flow, a.steps, a.dt).flow;
  const bool flowing = sp.flow.flow != flow::FlowKind::None;
  HexMesh m;
  if (a.adaptive && octree) {
    mesh::MeshHexOctreeParams op;
    op.hex = p;
    op.levels = levels;
    mesh::MeshHexOctreeReport o;
    m = call.call_stage("mesh_hex", [&](const Progress&) { return naming_input([&] { return mesh::mesh_hex_octree(labels, op, &o); }); });
    r.contour = o.contour, r.pillowing = o.pillowing, r.move = o.move, r.optimization = o.optimization, r.quality = o.quality;
    r.seconds = o.seconds;
    adaptive = {{"scheme", "octree"},          {"levels", levels},
                {"refined_cubes", o.refined_cubes}, {"cube_size", o.cube_size},
                {"hexes_before_pillow", o.hexes_before_pillow}, {"voxel_hexes", o.voxel_hexes},
                {"level_hexes", o.level_hexes},  {"transition_hexes", o.transition_hexes}};
  } else if (a.adaptive) {
    mesh::MeshHexAdaptiveParams ap;
    ap.hex = p;
    ap.levels = levels;
    mesh::MeshHexAdaptiveReport o;
    m = call.call_stage("mesh_hex", [&](const Progress&) { return naming_input([&] { return mesh::mesh_hex_adaptive(labels, ap, &o); }); });
    r.contour = o.contour, r.pillowing = o.pillowing, r.move = o.move, r.optimization = o.optimization, r.quality = o.quality;
    r.seconds = o.seconds;
    adaptive = {{"scheme", "sheets"}, {"levels", levels}, {"refined_cubes", o.refined_cubes}, {"cube_size", o.cube_size},
                {"hexes_before_pillow", o.hexes_before_pillow}, {"voxel_hexes", o.voxel_hexes}};
  } else if (flowing) {
    const core::Stopwatch smoothing;
    const DeviceFlow device = open_surface_flow(choice, call);
    flow::SmoothHexInterfacesReport sr;
    m = call.call_stage("mesh_hex", [&](const Progress& pr) {
      return naming_input([&] { return pipeline::mesh_hex_smoothed_on(device.flow, labels, p, sp, &r, &sr, pr); });
    });
    smooth = pipeline::smooth_report_json(sr, smoothing.seconds());
  } else {
    m = call.call_stage("mesh_hex", [&](const Progress&) { return naming_input([&] { return mesh::mesh_hex(labels, p, &r); }); });
  }
  if (flowing && a.adaptive) {
    const core::Stopwatch smoothing;
    const DeviceFlow device = open_surface_flow(choice, call);
    const flow::SmoothHexInterfacesReport sr =
        call.call_stage("smooth", [&](const Progress& pr) { return pipeline::smooth_hex_mesh(m, sp, device.flow, pr); });
    smooth = pipeline::smooth_report_json(sr, smoothing.seconds());
    r.quality = core::measure_hex_quality(m);
  }
  return m;
}

json hex_report(const HexArgs& a, const mesh::MeshHexReport& r, const core::HexMeshCheckReport& chk, const json& adaptive,
                const json& smooth, double seconds) {
  const auto& q = r.quality;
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
  j["doublets_after"] = a.pillow ? r.pillowing.doublets_after : chk.doublets;
  j["repaired_voxels"] = r.contour.repaired_voxels;
  j["optimisation"] = {{"moves", r.optimization.moves},
                       {"passes", r.optimization.passes},
                       {"below_target_before", r.optimization.below_target_before},
                       {"below_target_after", r.optimization.below_target_after},
                       {"seconds", r.optimization.seconds}};
  j["seconds"] = seconds;
  j["mesh_seconds"] = r.seconds;
  j["type"] = "hex";
  j["step"] = a.step;
  j["pillow"] = a.pillow ? "on" : "off";
  if (!adaptive.is_null()) j["adaptive"] = adaptive;
  if (!smooth.is_null()) j["smooth"] = smooth;
  j["check"] = pipeline::hex_check_report_json(chk);
  return j;
}

py::tuple mesh_hex(const py::tuple& labels_in, const HexArgs& a, const std::string& device, const py::object& progress) {
  LongCall call(progress);
  check_range("--step", a.step, 1, 16);
  check_range("--hex-mass-centre", a.hex_mass_centre, 0.0, 1.0);
  if (a.adaptive_scheme != "octree" && a.adaptive_scheme != "sheets")
    fail(ErrorKind::InvalidInput, "--adaptive-scheme: " + a.adaptive_scheme + " not in {sheets,octree}");
  const bool octree = a.adaptive_scheme == "octree";
  if (a.max_level) check_range("--max-level", *a.max_level, 0, 12);
  if (a.adaptive && a.max_level && !octree && *a.max_level > 4)
    fail(ErrorKind::InvalidInput, "--type hex --adaptive: --max-level B gives coarsest cubes of 3^B voxels; B must be at most 4");
  if (a.adaptive && a.max_level && octree && *a.max_level > 5)
    fail(ErrorKind::InvalidInput, "--type hex --adaptive-scheme octree: --max-level B gives coarsest cubes of 2^B voxels; B must be at most 5");
  const gpu::DeviceChoice choice = device_arg(device);
  flow_arg(a.flow, a.steps, a.dt);
  const LabelVolume input = labels_arg(labels_in, "labels");
  json report;
  HexMesh m = call.run([&] {
    const core::Stopwatch clock;
    const LabelVolume labels = pipeline::meshing_grid(input, a.step);
    mesh::MeshHexReport r;
    json adaptive, smooth;
    HexMesh mesh = hex_meshing(labels, a, choice, call, r, adaptive, smooth);
    if (a.step > 1) pipeline::use_source_voxels(r.contour.materials, input);
    const auto chk = core::check_hex_mesh(mesh);
    if (!chk.ok()) fail(ErrorKind::Internal, pipeline::hex_check_failure("labels", chk));
    report = hex_report(a, r, chk, adaptive, smooth, clock.seconds());
    return mesh;
  });
  return py::make_tuple(hex_mesh_arrays(std::move(m)), to_python(report));
}

}  // namespace

void bind_stages(py::module_& m) {
  m.def(
      "segment",
      [](const py::tuple& image, const py::object& mask, int classes, const std::string& method, std::optional<double> lambda,
         int omega, std::optional<uint64_t> seed, std::optional<int> random_candidates, const std::string& init, int max_iter,
         const std::string& bias, std::optional<double> lambda_noise, std::optional<int> bias_degree, std::optional<int> bias_degree_strong,
         bool interior_centroids, std::optional<int> bias_iterations, const std::string& device, const py::object& progress) {
        SegmentArgs a;
        a.classes = classes, a.method = method, a.lambda = lambda, a.omega = omega, a.seed = seed;
        a.random_candidates = random_candidates, a.init = init, a.max_iter = max_iter, a.bias = bias;
        a.lambda_noise = lambda_noise, a.bias_degree = bias_degree, a.bias_strong_degree = bias_degree_strong;
        a.interior_centroids = interior_centroids, a.bias_iterations = bias_iterations;
        return segment(image, mask, a, device, progress);
      },
      py::arg("image"), py::arg("mask"), py::arg("classes"), py::arg("method"), py::arg("lambda_"), py::arg("omega"), py::arg("seed"),
      py::arg("random_candidates"), py::arg("init"), py::arg("max_iter"), py::arg("bias"), py::arg("lambda_noise"),
      py::arg("bias_degree"), py::arg("bias_degree_strong"), py::arg("interior_centroids"), py::arg("bias_iterations"),
      py::arg("device"), py::arg("progress"), "hewmesh segment on a volume tuple; see hewmesh.segment.");
  m.def(
      "segment_store",
      [](const std::string& input, const std::string& output, int classes, const std::string& method, std::optional<double> lambda,
         int omega, int max_iter, const std::string& bias, uint64_t memory_limit, bool stream, int sweeps, const py::object& progress) {
        SegmentArgs a;
        a.classes = classes, a.method = method, a.lambda = lambda, a.omega = omega, a.max_iter = max_iter, a.bias = bias;
        if (sweeps < 0 || sweeps > 100) fail(ErrorKind::InvalidInput, "sweeps must be in [0, 100], got " + std::to_string(sweeps));
        return segment_store(input, output, a, memory_limit, stream, sweeps, progress);
      },
      py::arg("input"), py::arg("output"), py::arg("classes"), py::arg("method"), py::arg("lambda_"), py::arg("omega"),
      py::arg("max_iter"), py::arg("bias"), py::arg("memory_limit"), py::arg("stream"), py::arg("sweeps"), py::arg("progress"),
      "hewmesh segment STORE.zarr -o LABELS.zarr [--memory-limit] [--stream]; see hewmesh.segment_store.");
  m.def(
      "mesh_tet",
      [](const py::tuple& labels, int step, bool adaptive, int max_level, double mass_centre, bool mesh_background,
         const std::string& flow, std::optional<int> steps, double dt, bool improve, const std::string& size, const std::string& device,
         const py::object& progress) {
        TetArgs a;
        a.size = size;
        a.step = step, a.adaptive = adaptive, a.max_level = max_level, a.mass_centre = mass_centre;
        a.mesh_background = mesh_background, a.flow = flow, a.steps = steps, a.dt = dt, a.improve = improve;
        return mesh_tet(labels, a, device, progress);
      },
      py::arg("labels"), py::arg("step"), py::arg("adaptive"), py::arg("max_level"), py::arg("mass_centre"), py::arg("mesh_background"),
      py::arg("flow"), py::arg("steps"), py::arg("dt"), py::arg("improve"), py::arg("size"), py::arg("device"), py::arg("progress"),
      "hewmesh mesh (tets) on a labels tuple; see hewmesh.mesh_tet.");
  m.def(
      "mesh_hex",
      [](const py::tuple& labels, int step, bool pillow, bool repair, double hex_mass_centre, bool mesh_background, bool adaptive,
         const std::string& adaptive_scheme, std::optional<int> max_level, const std::string& flow, std::optional<int> steps,
         double dt, const std::string& device, const py::object& progress) {
        HexArgs a;
        a.step = step, a.pillow = pillow, a.repair = repair, a.hex_mass_centre = hex_mass_centre;
        a.mesh_background = mesh_background, a.adaptive = adaptive, a.adaptive_scheme = adaptive_scheme;
        a.max_level = max_level, a.flow = flow, a.steps = steps, a.dt = dt;
        return mesh_hex(labels, a, device, progress);
      },
      py::arg("labels"), py::arg("step"), py::arg("pillow"), py::arg("repair"), py::arg("hex_mass_centre"), py::arg("mesh_background"),
      py::arg("adaptive"), py::arg("adaptive_scheme"), py::arg("max_level"), py::arg("flow"), py::arg("steps"), py::arg("dt"),
      py::arg("device"), py::arg("progress"), "hewmesh mesh --type hex on a labels tuple; see hewmesh.mesh_hex.");
}

}  // namespace hewmesh::python
