// Segmenting an OME-Zarr image larger than memory (issue 23's streaming): two phases, so that no step
// holds the whole volume.
//
//   1. Globals: every s-th voxel along each axis (s the smallest stride whose sample has at most
//      sample_voxels voxels) is read, block by block, into a sample volume, and segmented in memory with
//      the given params (segment_volume: histogram start, bias field, λ, noise filter, volume-unbiased
//      offsets). Its generators, field (in the full volume's frame), scaling, filter weight, λ and offsets
//      are frozen (segment/frozen_segmentation.h).
//   2. Blocks: the volume is cut into blocks (a multiple of the label store's chunks, as large as the memory
//      limit allows); each is read with frozen_halo voxels of halo, segmented with the frozen globals
//      (segment_block_frozen), and its interior written to level 0 of the label store as whole chunks.
//      Then the speck merge runs over the label store a block at a time (merge_small_segments_blocks,
//      exactly merge_small_segments on the whole), and the store's pyramid is made from level 0 chunk by
//      chunk (io::OmeLabelWriter).
// Across ranks (mpi_world.h; `mpirun -np N hewmesh segment`): every rank does phase 1 itself on the same
// sample, and the ranks check that their frozen globals are bit-identical (a hash of their bytes; Error
// Internal when not); in phase 2, block t (blocks numbered x fastest, then y, then z) is segmented by rank
// t mod N, which writes its interior into rank 0's temporary store (io::OmeLabelWriter::attach: the store's
// folder must be on a file system every rank sees); the changed counts are summed exactly over the ranks;
// then rank 0 alone runs the speck merge, the class counts, the pyramid and the rename, while the others
// wait. The labels are those of one process, bit for bit, for any N. A rank that throws in any phase makes
// every rank throw the same AgreedError at the end of that phase (on_every_rank), and rank 0's writer then
// removes the temporary store: nothing appears at `labels`.
// So the labels equal, voxel for voxel, those of segment_frozen on the whole volume with the same frozen
// globals (the test tests/pipeline/test_streamed_segmentation.cpp checks it on volumes whose sizes are no
// multiple of the blocks). They differ from a full in-memory segment_volume in that the generators, field
// and offsets come from the sample, the iteration does not refit them, and it stops after a fixed number of
// sweeps: docs/benchmarks/large_volumes.md measures by how much.
//
// Memory (per rank; the default limit is the available memory shared among the ranks on the machine, and
// every rank uses the smallest rank's limit): memory_limit less a 48 MB baseline is the budget: the sample holds at most budget / 16 voxels
// (about 8 bytes per sample voxel while it is segmented, 16 while it is read); one block with its halo at
// about 16 bytes per voxel (the float block as read, the 16-bit f and g, labels, ring counts) fits the
// budget; the merge's blocks, about 24 bytes per voxel each, one per thread, fit it too. Never the whole
// volume.
#pragma once
#include <hewmesh/io/ome_zarr.h>
#include <hewmesh/pipeline/mpi_world.h>
#include <hewmesh/segment/frozen_segmentation.h>
#include <hewmesh/segment/merge_segments.h>
#include <hewmesh/segment/segment.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace hewmesh::pipeline {

struct StreamedSegmentParams {
  segment::SegmentParams segment;      // phase 1's params; merge and min_segment_voxels apply to the whole volume
  uint64_t memory_limit = 0;           // bytes for the blocks, per rank; 0: the available memory / ranks on the machine
  int sweeps = 8;                      // frozen Jacobi sweeps per block, [0, 100]
  int64_t sample_voxels = 32'000'000;  // phase 1's sample holds at most this many voxels, ≥ 4096
  // Phase 2's block side per axis, x, y, z, in voxels (each rounded up to that axis's chunks, at most the
  // volume); all 0: a cube as large as memory_limit allows.
  std::array<int64_t, 3> block{};
  int64_t volume = 0;                  // which 3D volume of a store with time/channel axes (--volume)
  io::ZarrWriteOptions write;          // the label store's chunks, compressor, pyramid, label name
  // Called with the fraction done (0..1) and a line, per phase and block (may be empty); what it throws
  // (Error(Cancelled)) ends the run with nothing written.
  // Called on every rank (the CLI prints rank 0's lines only).
  std::function<void(double fraction, const std::string& line)> progress;
  // The ranks that share phase 2's blocks (mpi_world.h); null: this process alone. Every rank calls
  // segment_streamed with the same image, labels and params.
  Communicator* world = nullptr;
};

struct StreamedSegmentReport {
  std::array<int64_t, 3> dims{};       // the volume, x, y, z
  uint64_t memory_limit = 0;           // the limit used (bytes)
  int stride = 1;                      // phase 1's sample stride
  std::array<int64_t, 3> sample_dims{};
  segment::SegmentReport sample;       // phase 1's report
  segment::FrozenSegmentation frozen;  // the globals phase 2 used
  int halo = 0;                        // voxels read around each block
  std::array<int64_t, 3> block{};      // block side, x, y, z
  int64_t blocks = 0;
  int ranks = 1;                       // the world's size
  std::vector<int64_t> rank_blocks;    // per rank, the blocks it segmented in phase 2
  std::vector<int64_t> changed;        // per sweep, voxels changed over the whole volume (owned voxels)
  segment::MergeSegmentsReport merge;
  std::array<int64_t, 3> merge_block{};  // the merge's blocks (smaller: it holds more per voxel)
  int64_t min_segment_voxels = 0;
  std::vector<int64_t> class_voxels;   // per output label 0 .. L − 1, after merging (merge and counts: on every rank)
  std::vector<double> class_volumes_mm3;
  double seconds_sample = 0, seconds_blocks = 0, seconds_merge = 0, seconds_write = 0, seconds = 0;
};

// Bytes an in-memory segmentation of a volume of `voxels` needs at its peak (measured: 7.06 bytes per voxel
// for uint8 input at 1024³, plus the reader's float image while the codes are made), used to decide when
// to stream.
uint64_t in_memory_segment_bytes(int64_t voxels);

// Segments level 0, volume p.volume of `image` into an OME-Zarr label store at `labels` (replaced only when
// complete; see io::OmeLabelWriter, whose checks of `labels` come before any work). Throws
// Error(InvalidInput) for more classes than the frozen segmentation runs (15), a volume index past the
// image's, or a memory_limit below the 48 MB baseline or too small for one block of the chunk size with
// its halo; and what reading, segmenting and writing throw. With a world of N > 1 ranks every error is
// an AgreedError thrown on every rank (mpi_world.h); Error(Internal) when the ranks' phase 1 globals differ.
StreamedSegmentReport segment_streamed(const io::OmeImage& image, const std::filesystem::path& labels,
                                       const StreamedSegmentParams& p);

// The report as `hewmesh segment --report` writes it for a streamed run: "streamed": {dims, stride, sample
// dims, halo, block, blocks, ranks, blocks per rank, changed per sweep, frozen globals, merge, seconds per phase}, "sample": the
// sample's segment report, class voxels and volumes in mm³.
nlohmann::json streamed_segment_report_json(const StreamedSegmentReport& r);

}  // namespace hewmesh::pipeline
