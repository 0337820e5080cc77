// The options of `hewmesh segment` (and of `stability`, which takes the same): the segmentation's
// parameters as the command line gives them, their translation to segment::SegmentParams, and the call
// that runs it on the device the policy picked. `bench segment` uses the same, so that it measures what
// `hewmesh segment` does with its defaults.
#pragma once
#include <hewmesh/gpu/context.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/segment/segment.h>

#include <CLI/CLI.hpp>

#include <optional>
#include <string>

namespace hewmesh::tool {

struct SegmentOptions {
  std::string input, output, mask, report, method = "hewcvt", bias = "auto", init, interior = "on", pv_volumes = "on";
  int classes = 4, omega = 1, max_iter = 50;
  std::optional<double> lambda, lambda_noise, pv_max_shift, denoise;
  std::optional<int> bias_degree, bias_strong_degree, bias_iterations, bias_max_degree, random_candidates;
  std::optional<uint64_t> seed;
  io::ReadOptions read;
  io::WriteOptions write;
  bool view = false, view_close = false;  // --view: live window; --view-close: close it at the end
  bool head = false, allow_openings = false;  // --head: the head model (segment_head)
  std::string modality = "auto";
  // Streaming (pipeline/streamed_segmentation.h): --memory-limit (empty: the machine's available memory),
  // --stream (stream whatever the size), --stream-sweeps, --stream-block (N or X,Y,Z voxels; empty or 0:
  // from the memory limit).
  std::string memory_limit, stream_block;
  bool stream = false;
  int stream_sweeps = 8;
};

// Adds the segmentation options (--classes, --method, --lambda, ..., and the read options) to cmd.
void add_segment_options(CLI::App* cmd, SegmentOptions& o);

// The params the options name; throws Error(InvalidInput) for a value outside its range.
segment::SegmentParams to_params(const SegmentOptions& o);

// segment_volume on the CPU (ctx null) or segment_volume_gpu on ctx; the second takes the image over and
// frees it once the segmentation holds its own copy of the intensities.
segment::SegmentResult segment_on(gpu::Context* ctx, const Volume& image, const LabelVolume* mask, const segment::SegmentParams& p);
segment::SegmentResult segment_on(gpu::Context* ctx, Volume&& image, const LabelVolume* mask, const segment::SegmentParams& p);

}  // namespace hewmesh::tool
