// run: hewmesh run (tools/hewmesh/cmd_run.cpp) through pipeline::run_pipeline, on a file or on an image
// in memory, with the pipeline's hooks turned into the Python progress callback, KeyboardInterrupt and
// the "hewmesh" logger; and defaults(), the engine's and the commands' defaults that the Python
// signatures repeat.
#include <hewmesh/error.h>
#include <hewmesh/flow/gho_flow.h>
#include <hewmesh/mesh/dual_contour_tet.h>
#include <hewmesh/mesh/dual_contour_tet_adaptive.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/pipeline/run_pipeline.h>
#include <hewmesh/quality/improve_tet_mesh.h>
#include <hewmesh/segment/segment.h>

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <filesystem>

#include "args.h"
#include "bindings.h"
#include "json_object.h"

namespace hewmesh::python {

namespace {

namespace fs = std::filesystem;

constexpr const char* kDefaultInput = "/usr/share/mricron/templates/ch2bet.nii.gz";

std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  for (std::size_t pos = 0; pos <= s.size();) {
    const std::size_t comma = std::min(s.find(',', pos), s.size());
    if (comma > pos) out.push_back(s.substr(pos, comma - pos));
    pos = comma + 1;
  }
  return out;
}

struct RunArgs {
  std::optional<fs::path> input;  // unset with an image in memory
  fs::path output;
  pipeline::PipelineParams params;  // the fields set directly
  std::string method, from, meshes, formats, flow;
  bool bias = true, improve = true, pillow = true;
  std::optional<std::string> dims, type, spacing;
  std::optional<int> volume;
  std::string device;
};

// hewmesh run's make_params.
pipeline::PipelineParams run_params(const RunArgs& o, bool image_given) {
  pipeline::PipelineParams p = o.params;
  p.input = o.input ? *o.input : image_given ? fs::path() : fs::path(kDefaultInput);
  p.output_dir = o.output;
  if (!o.input && !image_given && !fs::exists(p.input))
    fail(ErrorKind::Io, p.input.string() + ": the default input is missing (install Debian package mricron-data) or give IN");
  p.from = pipeline::parse_resume_from(o.from);
  const std::vector<std::string> meshes = split_commas(o.meshes);
  p.tet = std::find(meshes.begin(), meshes.end(), "tet") != meshes.end();
  p.hex = std::find(meshes.begin(), meshes.end(), "hex") != meshes.end();
  if (meshes.empty() || std::size_t(p.tet + p.hex) != meshes.size())
    fail(ErrorKind::InvalidInput, "--mesh " + o.meshes + ": expected tet, hex or tet,hex");
  p.flow = flow::parse_flow_kind(o.flow);
  p.formats = split_commas(o.formats);
  p.method = segment::parse_segment_method(o.method);
  p.bias = o.bias;
  p.improve = o.improve;
  p.pillow = o.pillow;
  p.device = device_arg(o.device);
  if (o.dims) p.read.raw.dims = io::parse_dims(*o.dims);
  if (o.type) io::parse_raw_type(*o.type, p.read.raw);
  if (o.spacing) p.read.raw.spacing = io::parse_spacing(*o.spacing);
  p.read.volume_index = o.volume;
  return p;
}

pipeline::PipelineHooks run_hooks(LongCall& call) {
  pipeline::PipelineHooks h;
  h.stage_started = [&call](const std::string& stage) {
    call.update(stage, 0.0, "started");
    pipeline::StageObserver o;
    o.progress = [&call, stage](double f, const std::string& detail) { call.update(stage, std::min(f, 0.999), detail); };
    o.finished = [&call, stage](const std::string& summary, double) { call.update(stage, 1.0, summary); };
    return o;
  };
  h.notice = [&call](const std::string& line) { call.notice(line); };
  h.cancel_requested = [&call] { return call.cancel_requested(); };
  return h;
}

py::object run(const py::object& image, RunArgs& a, const py::object& progress) {
  LongCall call(progress);
  const bool in_memory = !image.is_none();
  const pipeline::PipelineParams p = run_params(a, in_memory);
  std::optional<Volume> volume;
  if (in_memory) volume = volume_arg(image.cast<py::tuple>(), "image");
  pipeline::PipelineReport report;
  call.run([&] {
    const pipeline::PipelineHooks hooks = run_hooks(call);
    if (volume) pipeline::run_pipeline(p, std::move(*volume), &report, hooks);
    else pipeline::run_pipeline(p, &report, hooks);
  });
  return to_python(report.json);
}

py::dict defaults() {
  py::dict d;
  const segment::SegmentParams sp;
  d["segment"] = py::dict(py::arg("classes") = sp.classes, py::arg("omega") = sp.omega, py::arg("max_iter") = sp.max_iterations,
                          py::arg("method") = segment::to_string(sp.method), py::arg("bias") = sp.bias,
                          py::arg("interior_centroids") = sp.interior_centroids);
  const mesh::DualContourTetParams dc;
  const flow::GhoFlowParams gp;
  d["mesh_tet"] = py::dict(py::arg("max_level") = mesh::AdaptiveTetParams{}.max_level, py::arg("mass_centre") = dc.mass_centre_weight,
                           py::arg("mesh_background") = dc.mesh_background, py::arg("dt") = gp.dt);
  const mesh::MeshHexParams hp;
  d["mesh_hex"] = py::dict(py::arg("hex_mass_centre") = hp.mass_centre_weight, py::arg("pillow") = hp.pillow,
                           py::arg("repair") = hp.contour.repair, py::arg("dt") = gp.dt);
  d["smooth"] = py::dict(py::arg("dt") = gp.dt);
  const quality::ImproveTetMeshParams ip;
  d["improve"] = py::dict(py::arg("target_min_dihedral") = ip.target_min_dihedral, py::arg("max_passes") = ip.max_passes,
                          py::arg("volume_budget") = ip.max_volume_change, py::arg("restore_volumes") = ip.restore_volumes,
                          py::arg("surface_offsets") = ip.surface_offsets, py::arg("parts") = ip.parts,
                          py::arg("threads") = ip.threads, py::arg("part_passes") = ip.part_passes,
                          py::arg("cleanup_targets") = py::make_tuple(ip.cleanup_joe_liu, ip.cleanup_min_dihedral, ip.cleanup_max_dihedral),
                          py::arg("cleanup_rounds") = ip.cleanup_rounds);
  const pipeline::PipelineParams pp;
  d["run"] = py::dict(py::arg("classes") = pp.classes, py::arg("method") = segment::to_string(pp.method), py::arg("bias") = pp.bias,
                      py::arg("seed") = pp.seed, py::arg("max_iter") = pp.max_iterations, py::arg("mesh_step") = pp.mesh_step,
                      py::arg("adaptive") = pp.adaptive, py::arg("flow") = flow::to_string(pp.flow), py::arg("steps") = pp.flow_steps,
                      py::arg("improve") = pp.improve, py::arg("pillow") = pp.pillow);
  d["default_input"] = kDefaultInput;
  return d;
}

}  // namespace

void bind_run(py::module_& m) {
  m.def(
      "run",
      [](const std::optional<fs::path>& input, const py::object& image, const fs::path& output, int classes, const std::string& method,
         std::optional<double> lambda, bool bias, uint64_t seed, int max_iter, const std::string& from, const std::string& mesh,
         const std::string& formats, int mesh_step, bool adaptive, const std::string& flow, int steps, bool improve, bool pillow,
         const std::optional<std::string>& dims, const std::optional<std::string>& type, const std::optional<std::string>& spacing,
         std::optional<int> volume, const std::string& device, const py::object& progress) {
        RunArgs a;
        a.input = input, a.output = output;
        a.params.classes = classes, a.params.lambda = lambda, a.params.seed = seed, a.params.max_iterations = max_iter;
        a.params.mesh_step = mesh_step, a.params.adaptive = adaptive, a.params.flow_steps = steps;
        a.method = method, a.bias = bias, a.from = from, a.meshes = mesh, a.formats = formats, a.flow = flow;
        a.improve = improve, a.pillow = pillow, a.dims = dims, a.type = type, a.spacing = spacing, a.volume = volume;
        a.device = device;
        return run(image, a, progress);
      },
      py::arg("input"), py::arg("image"), py::arg("output"), py::arg("classes"), py::arg("method"), py::arg("lambda_"), py::arg("bias"),
      py::arg("seed"), py::arg("max_iter"), py::arg("from_"), py::arg("mesh"), py::arg("formats"), py::arg("mesh_step"),
      py::arg("adaptive"), py::arg("flow"), py::arg("steps"), py::arg("improve"), py::arg("pillow"), py::arg("dims"), py::arg("type"),
      py::arg("spacing"), py::arg("volume"), py::arg("device"), py::arg("progress"),
      "hewmesh run: pipeline::run_pipeline on a file (input) or a volume tuple (image); returns report.json's content.");
  m.def("defaults", &defaults, "The engine's and the commands' defaults that hewmesh's keyword arguments repeat.");
}

}  // namespace hewmesh::python
