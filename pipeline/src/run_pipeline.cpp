#include <hewmesh/pipeline/run_pipeline.h>

#include <hewmesh/core/stopwatch.h>
#include <hewmesh/error.h>
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/pipeline/device_policy.h>
#include <hewmesh/pipeline/head_report.h>
#include <hewmesh/pipeline/run_report.h>

#include <fmt/format.h>

#include <memory>

#include "hex_stage.h"
#include "run_state.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace hewmesh::pipeline {

ResumeFrom parse_resume_from(std::string_view s) {
  if (s == "segment") return ResumeFrom::Segment;
  if (s == "mesh") return ResumeFrom::Mesh;
  if (s == "smooth") return ResumeFrom::Smooth;
  fail(ErrorKind::InvalidInput, "--from " + std::string(s) + ": expected segment, mesh or smooth");
}

const char* to_string(ResumeFrom f) noexcept {
  switch (f) {
    case ResumeFrom::Segment: return "segment";
    case ResumeFrom::Mesh: return "mesh";
    case ResumeFrom::Smooth: return "smooth";
  }
  return "?";
}

namespace detail {
namespace {

// Everything that can be refused before the first stage runs.
void validate(const PipelineParams& p, bool image_given) {
  if (p.input.empty() && !image_given) fail(ErrorKind::InvalidInput, "no input volume given");
  if (!p.tet && !p.hex) fail(ErrorKind::InvalidInput, "no mesh to make: expected tet, hex or both");
  mesh_files(p, "check");
  if (p.classes < 2 || p.classes > 255) fail(ErrorKind::InvalidInput, "--classes must be in 2..255");
  if (p.mesh_step < 0 || p.mesh_step > 16)
    fail(ErrorKind::InvalidInput, fmt::format("mesh step must be in 1..16 (0: auto), got {}", p.mesh_step));
  if (p.flow_steps < 0) fail(ErrorKind::InvalidInput, fmt::format("smoothing steps must be at least 0, got {}", p.flow_steps));
  if (p.max_iterations < 1) fail(ErrorKind::InvalidInput, fmt::format("--max-iter must be at least 1, got {}", p.max_iterations));
  if (p.labels_from.given() && p.from != ResumeFrom::Mesh)
    fail(ErrorKind::InvalidInput, "labels or probability maps from another tool are meshed from mesh (--from mesh)");
  if (p.head && (p.tissues || p.labels_from.given()))
    fail(ErrorKind::InvalidInput, "the head model names its own tissues: not with a tissue table or labels from another tool");
  if (p.labels_from.given() && !p.labels_from.labels.empty() && !p.labels_from.prob.empty())
    fail(ErrorKind::InvalidInput, "--labels and --prob: expected one source of labels");
  tet_sizes(p);
}

void create_output_dir(const PipelineParams& p) {
  std::error_code ec;
  fs::create_directories(p.output_dir, ec);
  if (!fs::is_directory(p.output_dir)) fail(ErrorKind::Io, p.output_dir.string() + ": cannot create the output folder");
}

json parameters_json(const PipelineParams& p) {
  const char* meshes = p.tet && p.hex ? "tet,hex" : p.tet ? "tet" : "hex";
  json j = {{"classes", p.classes},
            {"method", to_string(p.method)},
            {"bias", !p.bias ? "off" : p.bias_select ? "auto" : "on"},
            {"seed", p.seed},
            {"max_iterations", p.max_iterations},
            {"from", to_string(p.from)},
            {"mesh", meshes},
            {"formats", fmt::format("{}", fmt::join(p.formats, ","))},
            {"flow", to_string(p.flow)},
            {"steps", p.flow_steps},
            {"improve", p.improve ? "on" : "off"},
            {"pillow", p.pillow ? "on" : "off"},
            {"mesh_step", p.mesh_step > 0 ? json(p.mesh_step) : json("auto")},
            {"adaptive", p.adaptive},
            {"tissues", p.tissues ? json(p.tissues->source) : json()},
            {"tags", p.tags == io::MeshTags::SimNIBS ? "simnibs" : "labels"},
            {"head", p.head ? json(p.head->allow_openings ? "allow-openings" : "closed") : json()},
            {"lambda", p.lambda ? json(*p.lambda) : json()}};
  if (!p.tet_sizes.empty()) j["tet_sizes"] = p.tet_sizes;
  return j;
}

// Both meshes: the hex stage starts beside the tet stages (not with live mesh views, which follow the
// stages in order). Null when it runs in order.
std::unique_ptr<HexBeside> start_hex_beside(RunState& s) {
  if (!s.p.tet || !s.p.hex || s.hooks.show_tet || s.hooks.show_hex) return nullptr;
  try {
    auto beside = std::make_unique<HexBeside>(s);
    if (s.hooks.notice) s.hooks.notice("[mesh-hex] started beside the tet stages");
    return beside;
  } catch (const Error&) {
    return nullptr;  // no second device context: the hex stage runs after the tet stages
  }
}

void run_stages(RunState& s) {
  const PipelineParams& p = s.p;
  run_stage(s, "load", [&](const Progress& pr) { return load_input(s, pr); });
  std::string notice;
  s.ctx = open_device(p.device, &notice);
  if (!notice.empty() && s.hooks.notice) s.hooks.notice(notice);
  s.report.device = device_label(s.ctx.get());
  s.json()["device"] = s.report.device;
  run_stage(s, "segment", [&](const Progress& pr) { return p.from == ResumeFrom::Segment ? segment_image(s, pr) : reuse_labels(s, pr); });
  run_stage(s, "mesh_grid", [&](const Progress& pr) { return make_mesh_grid(s, pr); });
  std::unique_ptr<HexBeside> beside = start_hex_beside(s);
  if (p.tet) {
    run_stage(s, "mesh_tet", [&](const Progress& pr) { return p.from == ResumeFrom::Smooth ? reuse_tet(s, pr) : mesh_tet(s, pr); });
    if (p.flow != flow::FlowKind::None) run_stage(s, "smooth", [&](const Progress& pr) { return smooth_tet(s, pr); });
    if (p.improve) run_stage(s, "improve", [&](const Progress& pr) { return improve_tet(s, pr); });
    run_stage(s, "write_tet", [&](const Progress& pr) { return write_tet(s, pr); });
  }
  if (beside) run_stage(s, "mesh_hex", [&](const Progress&) { return beside->join(s); });
  else if (p.hex) run_stage(s, "mesh_hex", [&](const Progress& pr) { return mesh_hex_stage(s, pr); });
  run_stage(s, "pictures", [&](const Progress& pr) { return write_pictures(s, pr); });
  if (p.head) s.json()["head_mesh_contacts"] = mesh_contacts_json(p.tet ? &s.tet : nullptr, p.hex ? &s.hex : nullptr, p.head->allow_openings);
  s.writes.finish();
}

// report.json and report.html, with the list of the folder's files.
void write_report_files(RunState& s, const core::Stopwatch& clock) {
  json& j = s.json();
  j["totals"]["seconds"] = clock.seconds();
  s.report.outputs.clear();
  for (const auto& e : fs::directory_iterator(s.dir))
    if (e.is_regular_file() && e.path().filename().string()[0] != '.') s.report.outputs.push_back(e.path().filename().string());
  s.report.outputs.push_back("report.json");
  s.report.outputs.push_back("report.html");
  j["outputs"] = s.report.outputs;
  const std::string text = j.dump(2);
  io::write_atomic(s.dir / "report.json", [&](std::ostream& out) { out << text << "\n"; });
  write_report_html(j, s.dir / "report.html");
}

}  // namespace

StageEnd write_pictures(RunState& s, const Progress&) {
  PictureSources src;
  src.image = &s.image;
  src.labels = s.labels.data.empty() ? nullptr : &s.labels;
  src.tet = s.tet.tets.empty() ? nullptr : &s.tet;
  src.hex = s.hex.hexes.empty() ? nullptr : &s.hex;
  const std::vector<Picture> pics = s.hooks.write_pictures ? s.hooks.write_pictures(src, s.dir) : write_slice_pictures(src, s.dir);
  json& j = s.json()["pictures"];
  j = json::array();
  for (const Picture& pic : pics) j.push_back({{"file", pic.file}, {"caption", pic.caption}});
  return {fmt::format("{} pictures", pics.size())};
}

}  // namespace detail

namespace detail {
namespace {

// Both overloads: image is the one given in memory, or null to read params.input.
void run(const PipelineParams& params, Volume* image, PipelineReport* report, const PipelineHooks& hooks) {
  validate(params, image != nullptr);
  create_output_dir(params);
  PipelineReport own;
  PipelineReport& r = report ? *report : own;
  r = PipelineReport{};
  core::Stopwatch clock;
  RunState s(params, hooks, r);
  if (image) {
    s.image = std::move(*image);
    s.image_given = true;
  }
  s.json()["version"] = HEWMESH_VERSION;
  s.json()["parameters"] = parameters_json(params);
  try {
    run_stages(s);
  } catch (...) {
    s.writes.wait_quietly();  // the finished stages' files are complete before the error leaves
    throw;
  }
  write_report_files(s, clock);
  r.seconds = clock.seconds();
}

}  // namespace
}  // namespace detail

int resolve_mesh_step(const PipelineParams& p, const Grid& g) {
  if (p.mesh_step > 0) return p.mesh_step;
  if (!p.head) return 3;
  const double finest = std::min({g.spacing[0], g.spacing[1], g.spacing[2]});
  if (!(finest > 0)) return 3;
  return static_cast<int>(std::clamp(std::lround(kHeadMeshCellMm / finest), 1L, 16L));
}

void run_pipeline(const PipelineParams& params, PipelineReport* report, const PipelineHooks& hooks) {
  detail::run(params, nullptr, report, hooks);
}

void run_pipeline(const PipelineParams& params, Volume image, PipelineReport* report, const PipelineHooks& hooks) {
  detail::run(params, &image, report, hooks);
}

}  // namespace hewmesh::pipeline
