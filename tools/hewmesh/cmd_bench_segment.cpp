// hewmesh bench segment [--size N | --dims NX,NY,NZ] [--chunk C] [--noise P] [--inu P] [--seed S]
// [--store DIR] [--keep]: segmentation of a large volume end to end. Writes the synthetic T1-like brain
// (segment/brain_phantom.h) as a uint8 OME-Zarr store chunk by chunk (never whole in memory), then does
// what `hewmesh segment DIR/phantom.zarr -o DIR/labels.zarr` does with its default options (the same
// read, params, device policy and writer), and scores the written labels against the phantom's true
// tissues chunk by chunk. One JSON line: dims, voxels, chunk, seconds per phase (generate, read, segment,
// write, score), iterations, voxel-iterations per second (voxels × iterations / segment seconds), peak
// RSS (VmHWM) overall and per phase (the high-water mark is reset at each phase's start where the kernel
// allows it), bytes per voxel (peak RSS / voxels) and SA over the brain's voxels. The stores are removed
// afterwards unless --keep. A benchmark: it never passes or fails on a time.
#include <hewmesh/error.h>
#include <hewmesh/io/ome_zarr.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/pipeline/device_policy.h>
#include <hewmesh/pipeline/streamed_segmentation.h>
#include <hewmesh/segment/brain_phantom.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "bench_util.h"
#include "commands.h"
#include "device.h"
#include "segment_options.h"
#include "volume_options.h"

namespace hewmesh::tool {

namespace {

namespace fs = std::filesystem;

struct SegmentBenchOptions {
  int64_t size = 128;
  std::string dims;  // "NX,NY,NZ", instead of --size
  int64_t chunk = 64;
  double noise = segment::BrainPhantomParams{}.noise_percent;
  double inu = segment::BrainPhantomParams{}.inu_percent;
  uint64_t seed = segment::BrainPhantomParams{}.seed;
  std::string store;  // the folder for phantom.zarr and labels.zarr (default: a new temporary folder)
  bool keep = false;
  std::string memory_limit;  // --memory-limit: stream past it, as `hewmesh segment` does
  bool stream = false;       // --stream: stream whatever the size
  int sweeps = 8;            // --stream-sweeps
};

// The folder the stores go in, and whether this run made it (and so removes it).
struct BenchFolder {
  fs::path path;
  bool made = false;
};

BenchFolder bench_folder(const std::string& store) {
  if (!store.empty()) {
    std::error_code ec;
    fs::create_directories(store, ec);
    if (!fs::is_directory(store)) fail(ErrorKind::Io, store + ": cannot create folder: " + ec.message());
    return {store, false};
  }
  std::string tmpl = (fs::temp_directory_path() / "hewmesh-bench-XXXXXX").string();
  if (!::mkdtemp(tmpl.data())) fail(ErrorKind::Io, tmpl + ": cannot create a temporary folder");
  return {tmpl, true};
}

// Runs one phase: resets the peak RSS, times f(), and records both under `name`.
template <class F>
void phase(nlohmann::json& j, const GlobalOptions& g, const char* name, F&& f) {
  if (!g.quiet) std::fprintf(stderr, "bench segment: %s ...\n", name);
  const bool reset = reset_peak_rss();
  const double seconds = time_seconds(f);
  j[std::string(name) + "_seconds"] = seconds;
  j["peak_rss_bytes_by_phase"][name] = peak_rss_bytes();
  j["peak_rss_reset"] = reset;
  if (!g.quiet) std::fprintf(stderr, "bench segment: %s %.2f s, peak RSS %.1f MB\n", name, seconds, peak_rss_bytes() / 1e6);
}

void bench_segment(const GlobalOptions& g, const SegmentBenchOptions& o) {
  if (o.dims.empty() && o.size < 1) fail(ErrorKind::InvalidInput, "--size must be at least 1");
  segment::BrainPhantomParams pp;
  pp.dims = o.dims.empty() ? std::array<int64_t, 3>{o.size, o.size, o.size} : io::parse_dims(o.dims);
  pp.noise_percent = o.noise;
  pp.inu_percent = o.inu;
  pp.seed = o.seed;
  segment::validate_brain_phantom(pp);
  if (o.chunk < 1) fail(ErrorKind::InvalidInput, "--chunk must be at least 1");
  const SegmentOptions defaults;  // `hewmesh segment`'s options as the command line leaves them
  const segment::SegmentParams params = to_params(defaults);
  const BenchFolder folder = bench_folder(o.store);
  const fs::path image_store = folder.path / "phantom.zarr", label_store = folder.path / "labels.zarr";
  io::ZarrWriteOptions zo;
  zo.chunks = {o.chunk, o.chunk, o.chunk};
  const int64_t voxels = pp.dims[0] * pp.dims[1] * pp.dims[2];

  nlohmann::json j;
  j["bench"] = "segment";
  j["dims"] = pp.dims;
  j["voxels"] = voxels;
  j["chunk"] = o.chunk;
  j["noise_percent"] = pp.noise_percent;
  j["inu_percent"] = pp.inu_percent;
  j["seed"] = pp.seed;
  j["rss_at_start_bytes"] = rss_bytes();
  auto ctx = open_device(g);
  gpu::Context* device = pipeline::segmentation_device(device_choice(g), ctx.get());
  j["device"] = pipeline::device_label(device);

  segment::BrainPhantomReport made;
  phase(j, g, "generate", [&] { made = segment::write_brain_phantom(pp, image_store, zo); });
  j["tissue_voxels"] = made.tissue_voxels;
  j["image_store_bytes"] = folder_bytes(image_store);
  const uint64_t limit = o.memory_limit.empty() ? io::available_memory() : parse_memory_size(o.memory_limit);
  int iterations = 0;
  if (o.stream || pipeline::in_memory_segment_bytes(voxels) > limit) {
    // Streamed, as `hewmesh segment --memory-limit` does past the limit: read, segment and write are one
    // phase; "iterations" counts the frozen sweeps plus the start (each a pass over every voxel).
    pipeline::StreamedSegmentParams sp;
    sp.segment = params;
    sp.memory_limit = limit;
    sp.sweeps = o.sweeps;
    pipeline::StreamedSegmentReport sr;
    phase(j, g, "segment", [&] { sr = pipeline::segment_streamed(io::open_ome_zarr(image_store), label_store, sp); });
    iterations = sp.sweeps + 1;
    j["streamed"] = pipeline::streamed_segment_report_json(sr)["streamed"];
    j["sample_iterations"] = sr.sample.iterations;
    j["memory_limit_bytes"] = limit;
  } else {
    Volume image;
    phase(j, g, "read", [&] { image = io::read_volume(image_store); });
    segment::SegmentResult r;
    // The image is handed over, as `hewmesh segment` does: freed once the segmentation has scaled it.
    phase(j, g, "segment", [&] { r = segment_on(device, std::move(image), nullptr, params); });
    phase(j, g, "write", [&] { io::write_labels(r.labels, label_store); });
    iterations = r.report.iterations;
    j["converged"] = r.report.converged;
    j["segment_report_seconds"] = r.report.seconds;
    // Where the segmentation's time went (SegmentReport): bias fits, the ω-ring counts (CPU path), the
    // partial-volume assignment after the loop, label sorting and merging.
    j["segment_parts_seconds"] = {{"bias", r.report.seconds_bias},
                                  {"counts", r.report.seconds_counts},
                                  {"volumes", r.report.seconds_volumes},
                                  {"merge", r.report.seconds_merge}};
  }
  j["iterations"] = iterations;
  segment::BrainPhantomScore score;
  phase(j, g, "score", [&] { score = segment::score_brain_phantom(pp, io::open_ome_zarr(label_store).arrays.at(0)); });

  int64_t peak = 0;
  for (const auto& [name, bytes] : j["peak_rss_bytes_by_phase"].items()) peak = std::max(peak, bytes.get<int64_t>());
  j["peak_rss_bytes"] = peak;
  j["bytes_per_voxel"] = double(peak) / double(voxels);
  j["voxel_iterations_per_second"] = double(voxels) * iterations / j["segment_seconds"].get<double>();
  j["sa"] = score.sa;
  j["brain_voxels"] = score.brain_voxels;
  nlohmann::json tissue_sa = nlohmann::json::array();
  for (int t = 1; t < segment::brain_tissue_count; ++t) {
    int64_t all = 0;
    for (int64_t n : score.confusion[static_cast<std::size_t>(t)]) all += n;
    tissue_sa.push_back(all ? double(score.confusion[static_cast<std::size_t>(t)][static_cast<std::size_t>(t)]) / double(all) : 0.0);
  }
  j["tissue_sa"] = tissue_sa;  // CSF, GM, WM: the fraction of each tissue's voxels labelled as it
  if (o.keep) {
    j["store"] = folder.path.string();
  } else {
    std::error_code ec;
    fs::remove_all(image_store, ec);
    fs::remove_all(label_store, ec);
    if (folder.made) fs::remove(folder.path, ec);
  }
  std::printf("%s\n", j.dump().c_str());
}

}  // namespace

void register_bench_segment(CLI::App& bench, GlobalOptions& g) {
  auto o = std::make_shared<SegmentBenchOptions>();
  auto* cmd = bench.add_subcommand("segment", "Segmentation of a synthetic brain of any size from OME-Zarr: seconds, iterations, "
                                              "voxel-iterations/s, peak RSS, bytes/voxel, SA");
  cmd->add_option("--size", o->size, "N: a volume of N x N x N voxels")->capture_default_str();
  cmd->add_option("--dims", o->dims, "NX,NY,NZ voxels instead of --size")->type_name("NX,NY,NZ");
  cmd->add_option("--chunk", o->chunk, "voxels per chunk side of the phantom store")->capture_default_str();
  cmd->add_option("--noise", o->noise, "Gaussian noise sigma, % of the white-matter intensity")->capture_default_str();
  cmd->add_option("--inu", o->inu, "peak-to-peak of the multiplicative non-uniformity, %")->capture_default_str();
  cmd->add_option("--seed", o->seed, "the noise's seed")->capture_default_str();
  cmd->add_option("--store", o->store, "folder for phantom.zarr and labels.zarr (default: a temporary folder)");
  cmd->add_flag("--keep", o->keep, "keep the stores (their folder is printed as \"store\")");
  cmd->add_option("--memory-limit", o->memory_limit, "stream the segmentation past this memory, as hewmesh segment does");
  cmd->add_flag("--stream", o->stream, "stream the segmentation whatever the size");
  cmd->add_option("--stream-sweeps", o->sweeps, "streamed: frozen sweeps per block")->check(CLI::Range(0, 100))->capture_default_str();
  cmd->callback([&g, o] { bench_segment(g, *o); });
}

}  // namespace hewmesh::tool
