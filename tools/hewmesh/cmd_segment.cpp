// hewmesh segment / evaluate / stability: HEWCVT-3D, EWCVT-3D and k-means segmentation (engine/segment,
// GPU driver host/kernels/segment_gpu), segmentation accuracy (SA, BR, Dice, confusion) and the SCV of
// the minimised energy over random initialisations. Progress per iteration goes to stderr.
#include <hewmesh/error.h>
#include <hewmesh/gpu/segment_gpu.h>
#include <hewmesh/segment/cvt_steps.h>
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/segment/segment.h>
#include <hewmesh/segment/segmentation_metrics.h>
#include <hewmesh/pipeline/command_reports.h>
#include <hewmesh/pipeline/device_policy.h>
#include <hewmesh/pipeline/head_report.h>
#include <hewmesh/segment/head_model.h>
#include <hewmesh/pipeline/mpi_world.h>
#include <hewmesh/pipeline/streamed_segmentation.h>
#include <hewmesh/io/ome_zarr.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>

#include "commands.h"
#include "device.h"
#include "live.h"
#include "segment_options.h"
#include "terminal.h"
#include "volume_options.h"

namespace hewmesh::tool {

namespace {

struct Loaded {
  Volume image;
  std::unique_ptr<LabelVolume> mask;
};

Loaded load(const SegmentOptions& o) {
  Loaded l;
  l.image = io::read_volume(o.input, o.read);
  if (!o.mask.empty()) {
    l.mask = std::make_unique<LabelVolume>(io::read_labels(o.mask, o.read));
    if (l.mask->grid.dims != l.image.grid.dims)
      fail(ErrorKind::InvalidInput, o.mask + ": mask dimensions differ from " + o.input);
  }
  return l;
}

segment::SegmentResult run_segment(gpu::Context* ctx, const Loaded& l, const segment::SegmentParams& p) {
  return segment_on(ctx, l.image, l.mask.get(), p);
}

// The same for the last use of l: the image is handed over and freed once the segmentation has scaled its
// own copy.
segment::SegmentResult run_segment_last(gpu::Context* ctx, Loaded& l, const segment::SegmentParams& p) {
  return segment_on(ctx, std::move(l.image), l.mask.get(), p);
}

void write_text(const std::string& path, const std::string& text) {
  io::write_atomic(path, [&](std::ostream& f) { f << text << "\n"; });
}

// --head: the head model's tissues (scalp, skull, CSF, GM, WM, eyes, air) instead of L classes.
void head_command(const GlobalOptions& g, SegmentOptions& o) {
  if (!o.mask.empty()) fail(ErrorKind::InvalidInput, "--mask: not with --head (the head model finds its own head mask)");
  install_interrupt_handlers();
  segment::HeadParams hp;
  hp.intensity = to_params(o);
  hp.modality = segment::parse_head_modality(o.modality);
  hp.allow_openings = o.allow_openings;
  hp.intensity.progress = [&g](const segment::SegmentIteration& it) {
    if (!g.quiet)
      std::fprintf(stderr, "iteration %3d  energy %.6g  relative change %.3e  changed %lld  (%.2f s)\n", it.iteration, it.energy,
                   it.relative_change, static_cast<long long>(it.changed), it.seconds);
    if (interrupt_requested()) fail(ErrorKind::Cancelled, fmt::format("interrupted after iteration {}", it.iteration));
  };
  const Volume image = io::read_volume(o.input, o.read);
  segment::HeadResult r = segment::segment_head(image, hp);
  io::write_labels(r.labels, o.output, o.write);
  if (!o.report.empty()) write_text(o.report, pipeline::head_report_json(r.report).dump(2));
  if (g.quiet) return;
  const auto& rep = r.report;
  std::fprintf(stderr, "%s: head model from a %s%s in %.1f s\n", o.output.c_str(), rep.modality == segment::HeadModality::CT ? "CT" : "T1",
               rep.modality_detected ? " (detected)" : "", rep.seconds);
  if (!rep.note.empty()) std::fprintf(stderr, "note: %s\n", rep.note.c_str());
  for (const auto& t : rep.tissues)
    if (t.label != 0) std::fprintf(stderr, "  %-6s %10lld voxels  %8.1f mL\n", t.name.c_str(), static_cast<long long>(t.voxels), t.volume_ml);
  std::fprintf(stderr, "  eyes found: %zu; forbidden contacts: %zu pairs before, %zu after; skull %s\n", rep.eyes.volume_ml.size(),
               rep.topology.forbidden_before.size(), rep.topology.forbidden_after.size(),
               rep.brain_extracted ? "not in the image" : rep.topology.skull_closed ? "closed" : "open");
}

bool is_zarr(const std::string& path) {
  std::filesystem::path store;
  std::string group;
  return io::split_zarr_path(path, store, group);
}

// Whether the input goes through the streamed segmentation: --stream, or an OME-Zarr input whose in-memory
// segmentation would need more than the memory allowed. Refuses what cannot stream.
bool streams(const SegmentOptions& o, uint64_t limit) {
  if (!is_zarr(o.input)) {
    if (o.stream) fail(ErrorKind::InvalidInput, "--stream: the input must be an OME-Zarr store (.zarr), read a block at a time");
    return false;
  }
  bool need = o.stream;
  if (!need) {
    std::filesystem::path store;
    std::string group;
    io::split_zarr_path(o.input, store, group);
    const io::OmeImage img = io::open_ome_zarr(store, group);
    need = pipeline::in_memory_segment_bytes(img.grid(0).voxel_count()) > limit;
    if (!need) return false;
  }
  if (!is_zarr(o.output))
    fail(ErrorKind::InvalidInput, o.output + ": a streamed segmentation writes an OME-Zarr label store; name the output X.zarr");
  if (!o.mask.empty()) fail(ErrorKind::InvalidInput, "--mask: not with a streamed segmentation");
  if (o.view) fail(ErrorKind::InvalidInput, "--view: not with a streamed segmentation");
  return true;
}

// --stream-block: "N" (a cube) or "X,Y,Z" voxels, each >= 0; "" or "0": {0, 0, 0}, from the memory limit.
std::array<int64_t, 3> parse_stream_block(const std::string& s) {
  if (s.empty()) return {0, 0, 0};
  try {
    std::size_t used = 0;
    if (s.find(',') == std::string::npos) {
      const long long n = std::stoll(s, &used);
      if (used == s.size() && n >= 0) return {n, n, n};
    } else {
      const std::array<int64_t, 3> b = io::parse_dims(s);
      if ((b[0] > 0 && b[1] > 0 && b[2] > 0) || (b[0] == 0 && b[1] == 0 && b[2] == 0)) return b;
    }
  } catch (const std::exception&) {
  }
  fail(ErrorKind::InvalidInput, "--stream-block " + s + ": expected N or X,Y,Z voxels, each at least 1 (or 0: from the memory limit)");
}

// The streamed segmentation (pipeline/streamed_segmentation.h), on the CPU; under mpirun its blocks are
// shared among the ranks (g.world), and rank 0 alone prints and writes the report. limit 0: the default.
void streamed_command(const GlobalOptions& g, const SegmentOptions& o, uint64_t limit) {
  pipeline::SingleProcess single;
  pipeline::Communicator& world = g.world ? *g.world : single;
  const bool lead = world.rank() == 0;
  pipeline::StreamedSegmentParams sp;
  sp.segment = to_params(o);
  sp.memory_limit = limit;
  sp.sweeps = o.stream_sweeps;
  sp.block = parse_stream_block(o.stream_block);
  sp.write = o.write.zarr;
  sp.volume = o.read.volume_index.value_or(0);
  sp.world = &world;
  sp.progress = [&g, lead](double, const std::string& line) {
    if (!g.quiet && lead) std::fprintf(stderr, "%s\n", line.c_str());
    if (interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");
  };
  std::filesystem::path store;
  std::string group;
  io::split_zarr_path(o.input, store, group);
  io::OmeImage img;
  pipeline::on_every_rank(world, [&] { img = io::open_ome_zarr(store, group); });
  const pipeline::StreamedSegmentReport r = pipeline::segment_streamed(img, o.output, sp);
  pipeline::on_every_rank(world, [&] {
    if (lead && !o.report.empty()) write_text(o.report, pipeline::streamed_segment_report_json(r).dump(2));
  });
  if (!g.quiet && lead)
    std::fprintf(stderr, "%s: streamed %s L=%d, %lld blocks of %lldx%lldx%lld (halo %d) on %d rank%s, %.1f s; %lld segments merged\n",
                 o.output.c_str(), to_string(r.frozen.method), r.frozen.classes(), static_cast<long long>(r.blocks),
                 static_cast<long long>(r.block[0]), static_cast<long long>(r.block[1]), static_cast<long long>(r.block[2]), r.halo,
                 r.ranks, r.ranks == 1 ? "" : "s", r.seconds, static_cast<long long>(r.merge.merged_segments));
}

// Under mpirun with N > 1 processes: refused without MPI (each process would write the same output);
// with it, the run streams (as --stream) and needs OME-Zarr input and output. The refusals are the same
// on every rank, so they are AgreedErrors, printed once.
void check_ranks(const GlobalOptions& g, SegmentOptions& o) {
  const int launched = pipeline::launcher_world_size();
  if (!pipeline::mpi_built_in() && launched > 1)
    throw pipeline::AgreedError(ErrorKind::InvalidInput,
                                fmt::format("hewmesh was built without MPI (HEWMESH_MPI), so each of the {} processes mpirun "
                                            "started would write {} alone; rebuild with libopenmpi-dev, or run one process",
                                            launched, o.output));
  const int ranks = g.world ? g.world->size() : 1;
  if (ranks == 1) return;
  const auto refuse = [ranks](const std::string& what) {
    throw pipeline::AgreedError(ErrorKind::InvalidInput, fmt::format("under mpirun ({} ranks) hewmesh segment streams: {}", ranks, what));
  };
  if (o.head) refuse("--head is not streamed; run it as one process");
  if (!is_zarr(o.input)) refuse(o.input + ": the input must be an OME-Zarr store (.zarr)");
  if (!is_zarr(o.output)) refuse(o.output + ": the output must be an OME-Zarr label store (name it X.zarr)");
  if (!o.mask.empty()) refuse("--mask: not with a streamed segmentation");
  if (o.view) refuse("--view: not with a streamed segmentation");
  o.stream = true;
}

void segment_command(const GlobalOptions& g, SegmentOptions& o) {
  check_ranks(g, o);
  if (o.head) return head_command(g, o);
  const uint64_t limit = o.memory_limit.empty() ? 0 : parse_memory_size(o.memory_limit);
  if (streams(o, limit ? limit : io::available_memory())) {
    install_interrupt_handlers();
    return streamed_command(g, o, limit);
  }
  install_interrupt_handlers();  // Ctrl-C stops after the current iteration; nothing is written then
  segment::SegmentParams p = to_params(o);
  Loaded l = load(o);
  auto ctx = open_device(g);
  if (live_hooks().image) live_hooks().image(l.image);
  p.progress = [&g, &p](const segment::SegmentIteration& it) {
    std::string line = fmt::format("iteration {:3d}  energy {:.6g}  relative change {:.3e}  changed {}  ({:.2f} s)",
                                   it.iteration, it.energy, it.relative_change, it.changed, it.seconds);
    if (!g.quiet) std::fprintf(stderr, "%s\n", line.c_str());
    const auto& live = live_hooks();
    if (live.status) live.status(fmt::format("segment: {}", line));
    if (live.labels && it.snapshot) live.labels(it.snapshot());
    if ((live.stop_requested && live.stop_requested()) || interrupt_requested())
      fail(ErrorKind::Cancelled, fmt::format("interrupted after iteration {} of at most {}", it.iteration, p.max_iterations));
  };
  segment::SegmentResult r = run_segment_last(pipeline::segmentation_device(device_choice(g), ctx.get()), l, p);
  if (live_hooks().labels) live_hooks().labels(r.labels);
  io::OutputSet outputs;  // the labels and the report: both renamed into place at the end, or neither
  io::write_labels(r.labels, o.output, o.write);
  if (!o.report.empty()) write_text(o.report, pipeline::segment_report_json(r.report).dump(2));
  if (interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");
  outputs.commit();
  if (!g.quiet)
    std::fprintf(stderr, "%s: %s L=%d, %d iterations, %.2f s on %s, %lld segments merged\n", o.output.c_str(),
                 to_string(r.report.method), r.report.classes, r.report.iterations, r.report.seconds,
                 r.report.device.c_str(), static_cast<long long>(r.report.merged_segments));
}

// "a:b,c:d" → map; unlisted labels map to 0.
std::map<int, int> parse_label_map(const std::string& s) {
  std::map<int, int> m;
  std::size_t pos = 0;
  while (pos < s.size()) {
    std::size_t comma = s.find(',', pos);
    std::string item = s.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    std::size_t colon = item.find(':');
    try {
      if (colon == std::string::npos) throw std::invalid_argument("no colon");
      m[std::stoi(item.substr(0, colon))] = std::stoi(item.substr(colon + 1));
    } catch (const std::exception&) {
      fail(ErrorKind::InvalidInput, "--truth-map: bad entry '" + item + "' (expected FROM:TO, e.g. '1:1,2:2,8:2,3:3')");
    }
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return m;
}

struct EvaluateOptions {
  std::string labels, truth, truth_map, mask, region = "all";
  bool json = false;
  int classes = 0;
  io::ReadOptions read;  // for headerless raw inputs (all files share them)
};

void evaluate_command(const GlobalOptions&, const EvaluateOptions& o) {
  LabelVolume seg = io::read_labels(o.labels, o.read), truth = io::read_labels(o.truth, o.read);
  if (seg.grid.dims != truth.grid.dims) fail(ErrorKind::InvalidInput, o.truth + ": dimensions differ from " + o.labels);
  if (!o.truth_map.empty()) {
    auto m = parse_label_map(o.truth_map);
    for (auto& v : truth.data) {
      auto it = m.find(v);
      v = static_cast<uint16_t>(it == m.end() ? 0 : it->second);
    }
  }
  std::unique_ptr<LabelVolume> region;
  if (!o.mask.empty()) {
    region = std::make_unique<LabelVolume>(io::read_labels(o.mask, o.read));
    if (region->grid.dims != seg.grid.dims) fail(ErrorKind::InvalidInput, o.mask + ": dimensions differ from " + o.labels);
  } else if (o.region == "truth") {
    region = std::make_unique<LabelVolume>(truth.grid, 0);
    for (std::size_t i = 0; i < truth.data.size(); ++i) region->data[i] = truth.data[i] != 0;
  }
  // Without --classes, the confusion matrix covers the labels present (any values up to 65535).
  segment::SegmentationScores s = segment::evaluate_segmentation(seg, truth, region.get(), std::max(o.classes, 0));
  if (interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");  // nothing printed after a Ctrl-C
  const int classes = s.classes;
  nlohmann::json j;
  j["sa"] = s.sa;
  j["br"] = s.br;
  j["labels"] = s.labels;
  j["dice"] = s.dice;
  j["evaluated_voxels"] = s.evaluated;
  j["truth_boundary_voxels"] = s.truth_boundary;
  nlohmann::json conf = nlohmann::json::array();
  for (int t = 0; t < classes; ++t) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < classes; ++c) row.push_back(s.confusion_at(t, c));
    conf.push_back(row);
  }
  j["confusion"] = conf;
  if (o.json) {
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("SA %.2f%%  BR %.2f%%  over %lld voxels\n", s.sa, s.br, static_cast<long long>(s.evaluated));
    for (int k = 0; k < classes; ++k)
      std::printf("  class %d  Dice %.4f\n", s.labels[static_cast<std::size_t>(k)], s.dice[static_cast<std::size_t>(k)]);
  }
}

struct StabilityOptions {
  SegmentOptions seg;
  int runs = 20;
  uint64_t first_seed = 1;
  bool json = false;
};

void stability_command(const GlobalOptions& g, StabilityOptions& o) {
  if (o.runs < 2) fail(ErrorKind::InvalidInput, "--runs must be at least 2");
  segment::SegmentParams p = to_params(o.seg);
  p.init = segment::SegmentInit::Random;
  p.progress = [](const segment::SegmentIteration& it) {
    if (cancel_requested()) fail(ErrorKind::Cancelled, fmt::format("interrupted in iteration {}", it.iteration));
  };
  Loaded l = load(o.seg);
  auto ctx = open_device(g);
  std::vector<double> energies, seconds;
  for (int r = 0; r < o.runs; ++r) {
    if (cancel_requested()) fail(ErrorKind::Cancelled, "interrupted");
    p.seed = o.first_seed + uint64_t(r);
    segment::SegmentResult res = run_segment(pipeline::segmentation_device(device_choice(g), ctx.get()), l, p);
    energies.push_back(res.report.final_energy);
    seconds.push_back(res.report.seconds);
    if (!g.quiet)
      std::fprintf(stderr, "run %d/%d seed %llu: energy %.6g, %d iterations, %.2f s\n", r + 1, o.runs,
                   static_cast<unsigned long long>(p.seed), res.report.final_energy, res.report.iterations,
                   res.report.seconds);
  }
  const double scv = segment::segmentation_coefficient_of_variation(energies);
  nlohmann::json j;
  j["method"] = to_string(p.method);
  j["runs"] = o.runs;
  j["scv_percent"] = scv;
  j["energies"] = energies;
  j["seconds"] = seconds;
  j["device"] = pipeline::device_label(pipeline::segmentation_device(device_choice(g), ctx.get()));
  if (o.json) std::printf("%s\n", j.dump().c_str());
  else std::printf("SCV %.4f%% over %d runs (%s)\n", scv, o.runs, to_string(p.method));
}

}  // namespace

void register_segment(CLI::App& app, GlobalOptions& g) {
  {
    auto o = std::make_shared<SegmentOptions>();
    auto* cmd = app.add_subcommand("segment", "Segment a 3D image into L classes (HEWCVT-3D, EWCVT-3D or k-means)");
    cmd->add_option("input", o->input, "input volume")->required();
    cmd->add_option("-o,--output", o->output, "output labels (.nii/.nii.gz, .nrrd, .mha, or .zarr: OME-Zarr labels/)")->required();
    cmd->add_option("--report", o->report, "write a JSON report here");
    add_write_options(cmd, o->write);
    add_segment_options(cmd, *o);
    cmd->add_flag("--head", o->head,
                  "whole-head model: labels 1 scalp, 2 skull, 3 CSF, 4 GM, 5 WM, 6 eyes, 7 air from a T1 or a head CT (--classes is "
                  "not used; a brain-extracted T1 gets CSF, GM, WM only)");
    cmd->add_option("--modality", o->modality, "with --head: auto (CT when many voxels are below -500 HU) | t1 | ct")
        ->check(CLI::IsMember({"auto", "t1", "ct"}))
        ->capture_default_str();
    cmd->add_flag("--allow-openings", o->allow_openings, "with --head: the skull need not close over the CSF (CSF may touch scalp, eyes, air)");
    cmd->add_option("--memory-limit", o->memory_limit,
                    "memory the segmentation may use (bytes, or with K, M, G, T; default: the machine's available memory): an "
                    "OME-Zarr input that needs more in memory (about 7.5 bytes per voxel) is segmented block by block (--stream)");
    cmd->add_flag("--stream", o->stream,
                  "segment block by block whatever the size: globals from a strided sample, then each block with them frozen "
                  "(OME-Zarr input and output)");
    cmd->add_option("--stream-sweeps", o->stream_sweeps, "streamed: Jacobi sweeps per block with the frozen globals")
        ->check(CLI::Range(0, 100))
        ->capture_default_str();
    cmd->add_option("--stream-block", o->stream_block,
                    "streamed: block side in voxels, N or X,Y,Z, each rounded up to whole chunks (default 0: a cube as large as "
                    "--memory-limit allows)");
    cmd->add_flag("--view", o->view, "show the iterations live in a window (closing it lets the job finish)");
    cmd->add_flag("--view-close", o->view_close, "with --view: close the window when the job ends");
    cmd->callback([&g, o] {
      if (o->view) run_with_live_view(g, [&g, o] { segment_command(g, *o); }, o->view_close);
      else segment_command(g, *o);
    });
  }
  {
    auto o = std::make_shared<EvaluateOptions>();
    auto* cmd = app.add_subcommand("evaluate", "Segmentation accuracy against a truth: SA, BR (2 voxels), Dice, confusion");
    cmd->add_option("labels", o->labels, "segmentation labels")->required();
    cmd->add_option("--truth", o->truth, "ground-truth labels")->required();
    cmd->add_option("--truth-map", o->truth_map, "map truth labels, 'FROM:TO,...' (unlisted labels become 0)");
    cmd->add_option("--mask", o->mask, "evaluate only where this image is non-zero");
    cmd->add_option("--region", o->region, "all | truth (voxels whose mapped truth is non-zero), when no --mask")
        ->check(CLI::IsMember({"all", "truth"}))
        ->capture_default_str();
    cmd->add_option("--classes", o->classes, "number of classes: labels 0..N-1 (default: the labels present, any values up to 65535)");
    cmd->add_flag("--json", o->json, "print JSON");
    add_read_options(cmd, o->read);
    cmd->callback([&g, o] { evaluate_command(g, *o); });
  }
  {
    auto o = std::make_shared<StabilityOptions>();
    auto* cmd = app.add_subcommand("stability", "SCV (eq. 14) of the minimised energy over N random initialisations");
    cmd->add_option("input", o->seg.input, "input volume")->required();
    cmd->add_option("--runs", o->runs, "number of random initialisations")->capture_default_str();
    cmd->add_option("--first-seed", o->first_seed, "seed of the first run (then +1)")->capture_default_str();
    cmd->add_flag("--json", o->json, "print JSON");
    add_segment_options(cmd, o->seg);
    cmd->callback([&g, o] { stability_command(g, *o); });
  }
}

}  // namespace hewmesh::tool
