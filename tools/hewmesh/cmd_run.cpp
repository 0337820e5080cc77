// hewmesh run: the whole pipeline (hewmesh/pipeline/run_pipeline.h), image -> segmentation -> meshes ->
// smoothing -> improvement, with report.json / report.html and pictures in one output folder. This file
// turns the options into PipelineParams and supplies the hooks: a StageProgress line per stage, notices,
// Ctrl-C and the live window's Stop button as cancellation, the live views and the viewer's pictures.
#include <hewmesh/error.h>
#include <hewmesh/io/probability_maps.h>
#include <hewmesh/pipeline/run_pipeline.h>

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <optional>

#include "commands.h"
#include "device.h"
#include "flow_options.h"
#include "live.h"
#include "run_pictures.h"
#include "terminal.h"
#include "tissue_options.h"
#include "volume_options.h"

namespace fs = std::filesystem;

namespace hewmesh::tool {

namespace {

constexpr const char* kDefaultInput = "/usr/share/mricron/templates/ch2bet.nii.gz";

// The options as typed; run() turns them into PipelineParams.
struct RunOptions {
  std::string input, output = "hewmesh-out";
  pipeline::PipelineParams params;
  std::string method = "hewcvt", bias = "auto", from = "segment", meshes = "tet,hex", formats, flow = "gho";
  std::string improve = "on", pillow = "on";
  std::string mesh_step = "auto";  // --mesh-step: auto or 1..16
  bool view = false;        // --view: a live window
  bool view_close = false;  // --view-close: close it when the job ends
  TissueOptions tissues;    // --tissues, --prob, --tags, ...
  std::string labels;       // --labels: another tool's label volume
  bool from_given = false;  // --from was given (else --labels / --prob imply mesh)
  bool head = false, allow_openings = false;  // --head: the head model (segment_head)
  std::string modality = "auto";
  std::optional<int> steps;  // --steps; unset: the pipeline's default, or kHeadFlowSteps with --head
};

// Flow steps of a head run unless --steps says otherwise: on the head's meshing grid the interfaces are
// as smooth after these as after the pipeline's 100 (mean hex interface angle 12.4° against 12.0°), the
// tets that come out of the flow need less repair, and the bounds hold with a margin.
constexpr int kHeadFlowSteps = 50;

// --tissues, --labels, --prob, --tags: labels from elsewhere are meshed from mesh, and without IN their
// own file is the image the pictures show (a 4D map file: its first volume).
void tissue_params(const RunOptions& o, pipeline::PipelineParams& p) {
  if (!o.tissues.tissues.empty()) p.tissues = tissue_table(o.tissues);
  p.labels_from = tissue_source(o.tissues, o.labels);
  p.tags = io::parse_mesh_tags(o.tissues.tags);
  p.msh_version = io::parse_gmsh_version(o.tissues.msh_version);
  if (!p.labels_from.given()) return;
  if (!o.from_given) p.from = pipeline::ResumeFrom::Mesh;
  if (!o.input.empty()) return;
  if (!o.labels.empty()) {
    p.input = o.labels;
    return;
  }
  const io::ProbabilitySpec spec = io::parse_probability_spec(o.tissues.prob);
  p.input = spec.named.empty() ? spec.single : spec.named.front().second;
  if (spec.named.empty() && !p.read.volume_index) p.read.volume_index = 0;
}

// "a,b,c" -> {"a", "b", "c"}, empty items dropped.
std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  for (std::size_t pos = 0; pos <= s.size();) {
    const std::size_t comma = std::min(s.find(',', pos), s.size());
    if (comma > pos) out.push_back(s.substr(pos, comma - pos));
    pos = comma + 1;
  }
  return out;
}

pipeline::PipelineParams make_params(const GlobalOptions& g, const RunOptions& o) {
  pipeline::PipelineParams p = o.params;
  p.input = o.input.empty() ? kDefaultInput : o.input;
  p.output_dir = o.output;
  p.from = pipeline::parse_resume_from(o.from);
  tissue_params(o, p);
  if (p.input == kDefaultInput && !fs::exists(p.input))
    fail(ErrorKind::Io, p.input.string() + ": the default input is missing (install Debian package mricron-data) or give IN");
  const std::vector<std::string> meshes = split_commas(o.meshes);
  p.tet = std::find(meshes.begin(), meshes.end(), "tet") != meshes.end();
  p.hex = std::find(meshes.begin(), meshes.end(), "hex") != meshes.end();
  if (meshes.empty() || std::size_t(p.tet + p.hex) != meshes.size())
    fail(ErrorKind::InvalidInput, "--mesh " + o.meshes + ": expected tet, hex or tet,hex");
  p.flow = flow::parse_flow_kind(o.flow);
  if (o.steps) p.flow_steps = *o.steps;
  else if (o.head) p.flow_steps = kHeadFlowSteps;
  p.formats = split_commas(o.formats);
  p.method = segment::parse_segment_method(o.method);
  p.mesh_step = o.mesh_step == "auto" ? 0 : std::stoi(o.mesh_step);  // the option's check took 1..16
  p.bias = o.bias != "off";
  p.bias_select = o.bias == "auto";
  p.improve = o.improve == "on";
  p.pillow = o.pillow == "on";
  p.device = device_choice(g);
  if (o.head) {
    segment::HeadParams hp;
    hp.modality = segment::parse_head_modality(o.modality);
    hp.allow_openings = o.allow_openings;
    p.head = hp;
  } else if (o.allow_openings || o.modality != "auto") {
    fail(ErrorKind::InvalidInput, "--modality and --allow-openings go with --head");
  }
  return p;
}

// A StageProgress line per stage, named as the report names it with '-' for '_' ("mesh-tet").
pipeline::StageObserver observe(const GlobalOptions& g, const std::string& stage) {
  std::string name = stage;
  std::replace(name.begin(), name.end(), '_', '-');
  auto bar = std::make_shared<StageProgress>(g, name, stage == "segment" ? "it" : stage == "smooth" ? "step" : "");
  return {[bar](double f, const std::string& detail) { bar->update(f, detail); },
          [bar](const std::string& summary, double seconds) { bar->finish(summary, seconds); }};
}

pipeline::PipelineHooks make_hooks(const GlobalOptions& g) {
  pipeline::PipelineHooks h;
  h.stage_started = [&g](const std::string& stage) { return observe(g, stage); };
  h.notice = [&g](const std::string& line) { notice(g, line); };
  h.cancel_requested = [] { return cancel_requested(); };
  const LiveHooks& live = live_hooks();  // set while a live window is attached
  h.show_image = live.image;
  h.show_labels = live.labels;
  h.show_tet = live.tet;
  h.show_hex = live.hex;
  h.write_pictures = [&g](const pipeline::PictureSources& src, const fs::path& dir) { return write_run_pictures(g, src, dir); };
  return h;
}

void run(const GlobalOptions& g, const RunOptions& o) {
  install_interrupt_handlers();
  const pipeline::PipelineParams p = make_params(g, o);
  pipeline::PipelineReport report;
  pipeline::run_pipeline(p, &report, make_hooks(g));
  notice(g, fmt::format("hewmesh run: done in {:.1f} s; outputs in {}", report.seconds, p.output_dir.string()));
}

}  // namespace

void register_run(CLI::App& app, GlobalOptions& g) {
  auto o = std::make_shared<RunOptions>();
  pipeline::PipelineParams& p = o->params;
  auto* cmd = app.add_subcommand("run", "The whole pipeline: segment -> mesh -> report (default input: Colin27 ch2bet)");
  cmd->add_option("input", o->input, std::string("input volume (default ") + kDefaultInput + ")");
  cmd->add_option("-o,--output", o->output, "output folder")->capture_default_str();
  cmd->add_option("--classes", p.classes, "number of tissue classes L, background included")->check(CLI::Range(2, 255))->capture_default_str();
  cmd->add_option("--method", o->method, "segmentation: hewcvt | ewcvt | kmeans")->capture_default_str();
  cmd->add_option("--lambda", p.lambda, "edge-weight λ (default: per method)")->check(number_above(0, false));
  cmd->add_option("--bias", o->bias, "joint bias-field correction: auto (its degree, none included, chosen by the data) | on (forced) | off (the paper)")->check(CLI::IsMember({"auto", "on", "off"}))->capture_default_str();
  cmd->add_option("--seed", p.seed, "random seed")->capture_default_str();
  cmd->add_option("--max-iter", p.max_iterations, "segmentation iterations at most")->check(CLI::Range(1, 1000000))->capture_default_str();
  auto* from = cmd->add_option("--from", o->from, "resume: segment | mesh (reuses DIR/labels.nii.gz) | smooth (reuses DIR/tet_raw.vtu)")
                   ->capture_default_str();
  cmd->add_option("--mesh", o->meshes, "meshes to make: tet, hex or tet,hex")->capture_default_str();
  cmd->add_option("--mesh-step", o->mesh_step,
                  "mesh the labels on a grid this many voxels coarser (majority vote; on anisotropic voxels per axis, for cells of this "
                  "many times the finest spacing), 1..16 (1 = full resolution), or auto: 3, and with --head the step whose cells "
                  "are nearest 3 mm (3 at 1 mm, 2 at 2 mm)")
      ->check(CLI::IsMember({"auto"}) | CLI::Range(1, 16))
      ->capture_default_str();
  auto* adaptive = cmd->add_flag("--adaptive", p.adaptive,
                "adaptive meshes, the same interfaces as the uniform ones: tets on a 2:1 balanced voxel octree "
                "(dual_contour_tet_adaptive, up to 32 voxels), hexes by the 2:1 octree of pillowed sheets (mesh_hex_octree, up to 8 voxels; "
                "the flow then smooths the finished hex mesh)");
  cmd->add_option("--size", p.tet_sizes,
                  "with --adaptive: per-tissue element size of the tet mesh, the longest leaf edge in mm on the meshing "
                  "grid: NAME=MM,... (tissue names, with --head scalp, skull, CSF, GM, WM, eyes, air, or label numbers) and "
                  "default=MM for the rest; below one voxel clamps to one voxel")
      ->needs(adaptive)
      ->type_name("SPEC");
  cmd->add_option("--formats", o->formats, "mesh formats besides .vtu: msh,mesh,inp");
  cmd->add_option("--flow", o->flow, "interface smoothing: gho | gho-iso | laplace | none")->capture_default_str();
  cmd->add_option("--steps", o->steps, fmt::format("smoothing steps (default {}; {} with --head)", p.flow_steps, kHeadFlowSteps))
      ->check(CLI::Range(0, 1000000));
  cmd->add_option("--gate-rounds", p.flow_gate_rounds,
                  "the tet mesh's interface vertices go to the flow's positions in this many rounds, each move "
                  "stopping short where it would flatten tets (0: straight to them)")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  cmd->add_option("--improve", o->improve, "tet quality improvement: on | off")->check(CLI::IsMember({"on", "off"}))->capture_default_str();
  cmd->add_option("--pillow", o->pillow, "hex pillowing: on | off")->check(CLI::IsMember({"on", "off"}))->capture_default_str();
  add_read_options(cmd, p.read);
  cmd->add_option("--labels", o->labels,
                  "mesh a label volume made by another tool (FreeSurfer, SynthSeg, charm, ...) instead of segmenting: "
                  "relabelled by --tissues, written to DIR/labels.nii.gz; implies --from mesh; IN defaults to it")
      ->type_name("FILE");
  add_tissue_options(cmd, o->tissues);
  cmd->add_flag("--head", o->head,
                "whole-head model: tissues scalp, skull, CSF, GM, WM, eyes, air from a T1 or a head CT (as segment --head; --classes is "
                "not used), named with their SimNIBS tags in every mesh file");
  cmd->add_option("--modality", o->modality, "with --head: auto (CT when many voxels are below -500 HU) | t1 | ct")
      ->check(CLI::IsMember({"auto", "t1", "ct"}))
      ->capture_default_str();
  cmd->add_flag("--allow-openings", o->allow_openings, "with --head: the skull need not close over the CSF");
  cmd->add_flag("--view", o->view, "show the stages live in a window (closing it lets the job finish; its Stop button stops it)");
  cmd->add_flag("--view-close", o->view_close, "with --view: close the window when the job ends");
  cmd->callback([&g, o, from] {
    o->from_given = from->count() > 0;
    if (o->view) run_with_live_view(g, [&g, o] { run(g, *o); }, o->view_close);
    else run(g, *o);
  });
}

}  // namespace hewmesh::tool
