#include <hewmesh/core/stopwatch.h>
#include <hewmesh/error.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/pipeline/command_reports.h>
#include <hewmesh/pipeline/streamed_segmentation.h>
#include <hewmesh/segment/merge_segments_blocks.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <thread>

namespace hewmesh::pipeline {

namespace {

using Box = std::array<int64_t, 3>;

int64_t ceil_div(int64_t a, int64_t b) { return (a + b - 1) / b; }

// Bytes per voxel of a block (with its halo) while it is segmented: the float block as read (4), f and
// g (2 + 2), the noise filter's second f (2), labels (1), packed ring counts (2), the interior as uint16 for
// the writer (2, at most), and slack for the codec buffers.
constexpr double kBlockBytesPerVoxel = 16.0;

// The merge's bytes per voxel of each block in flight (merge_segments_blocks.h: about 20).
constexpr double kMergeBytesPerVoxel = 24.0;
// What the process holds besides the blocks: its code, the reader's and writer's chunk buffers per thread.
constexpr double kBaselineBytes = 48e6;

// The smallest stride whose sample has at most max_voxels voxels.
int sample_stride(const Box& dims, int64_t max_voxels) {
  for (int s = 1;; ++s) {
    const double n = double(ceil_div(dims[0], s)) * double(ceil_div(dims[1], s)) * double(ceil_div(dims[2], s));
    if (n <= double(max_voxels)) return s;
  }
}

// Every s-th voxel (x, y, z multiples of s) of level 0, read a slab of blocks at a time.
Volume read_sample(const io::OmeImage& image, int64_t volume, int s, const Box& dims, int64_t read_block) {
  const Grid full = image.grid(0);
  const Box sd{ceil_div(dims[0], s), ceil_div(dims[1], s), ceil_div(dims[2], s)};
  Grid g = Grid::axis_aligned(sd, {full.spacing[0] * s, full.spacing[1] * s, full.spacing[2] * s});
  g.voxel_to_world = full.voxel_to_world;
  for (int a = 0; a < 3; ++a) g.voxel_to_world.block<3, 1>(0, a) *= double(s);
  Volume out(g, 0.0f);
  // Blocks on a grid of multiples of s (so each block's first sampled voxel is at its start).
  const int64_t b = std::max<int64_t>(s, read_block / s * s);
  for (int64_t z0 = 0; z0 < dims[2]; z0 += b)
    for (int64_t y0 = 0; y0 < dims[1]; y0 += b)
      for (int64_t x0 = 0; x0 < dims[0]; x0 += b) {
        const Box lo{x0, y0, z0}, hi{std::min(dims[0], x0 + b), std::min(dims[1], y0 + b), std::min(dims[2], z0 + b)};
        const Volume v = io::read_ome_zarr_region(image, 0, volume, lo, hi);
        const int64_t nx = hi[0] - lo[0], ny = hi[1] - lo[1];
        for (int64_t z = 0; z < hi[2] - lo[2]; z += s)
          for (int64_t y = 0; y < ny; y += s)
            for (int64_t x = 0; x < nx; x += s)
              out.data[static_cast<std::size_t>(g.index((x0 + x) / s, (y0 + y) / s, (z0 + z) / s))] =
                  v.data[static_cast<std::size_t>(x + nx * (y + ny * z))];
      }
  return out;
}

// Phase 2's block, x, y, z: p.block rounded up to whole chunks per axis when given; else a cube, a multiple
// of the chunks (the largest chunk side), as large as the memory allows with the halo; at most the volume.
Box block_shape(const StreamedSegmentParams& p, const Box& dims, int64_t chunk, int halo, uint64_t limit) {
  const int given = int(std::count_if(p.block.begin(), p.block.end(), [](int64_t b) { return b > 0; }));
  if (given == 3) {
    Box b;
    for (std::size_t a = 0; a < 3; ++a) {
      const int64_t c = std::max<int64_t>(1, std::min(p.write.chunks[a], dims[a]));
      b[a] = std::min(dims[a], ceil_div(p.block[a], c) * c);
    }
    return b;
  }
  if (given != 0) fail(ErrorKind::InvalidInput, "--stream-block: give a side for every axis, or none");
  const int64_t largest = std::max({dims[0], dims[1], dims[2]});
  int64_t best = 0;
  for (int64_t k = 1; (k - 1) * chunk < largest; ++k) {
    const double side = double(k * chunk + 2 * halo);
    if (side * side * side * kBlockBytesPerVoxel > double(limit)) break;
    best = k * chunk;
  }
  if (best == 0)
    fail(ErrorKind::InvalidInput, fmt::format("--memory-limit: {:.0f} MB do not hold one block of {} voxels with its halo of {} "
                                              "({:.0f} MB); allow more memory or use smaller chunks",
                                              double(limit) / 1e6, chunk, halo,
                                              std::pow(double(chunk + 2 * halo), 3) * kBlockBytesPerVoxel / 1e6));
  return {std::min(best, dims[0]), std::min(best, dims[1]), std::min(best, dims[2])};
}

// The blocks of phase 2: block t (x fastest, then y, then z) covers [begin(t), end(t)).
struct BlockGrid {
  Box dims, side, count;
  BlockGrid(const Box& d, const Box& s) : dims(d), side(s), count{ceil_div(d[0], s[0]), ceil_div(d[1], s[1]), ceil_div(d[2], s[2])} {}
  int64_t size() const { return count[0] * count[1] * count[2]; }
  Box begin(int64_t t) const { return {t % count[0] * side[0], t / count[0] % count[1] * side[1], t / (count[0] * count[1]) * side[2]}; }
  Box end(int64_t t) const {
    const Box b = begin(t);
    return {std::min(dims[0], b[0] + side[0]), std::min(dims[1], b[1] + side[1]), std::min(dims[2], b[2] + side[2])};
  }
};

// Block t of bg read with its halo, segmented with the frozen globals, and its interior written to level 0;
// its changed voxels per sweep added to `changed`.
void segment_one_block(const io::OmeImage& image, const StreamedSegmentParams& p, const segment::FrozenSegmentation& fz,
                       const BlockGrid& bg, int halo, int64_t t, io::OmeLabelWriter& writer, std::vector<int64_t>& changed) {
  const Box b0 = bg.begin(t), b1 = bg.end(t);
  Box h0, h1;
  for (std::size_t a = 0; a < 3; ++a) {
    h0[a] = std::max<int64_t>(0, b0[a] - halo);
    h1[a] = std::min(bg.dims[a], b1[a] + halo);
  }
  std::vector<uint8_t> l;
  const Box n{h1[0] - h0[0], h1[1] - h0[1], h1[2] - h0[2]};
  const std::array<Box, 2> own{Box{b0[0] - h0[0], b0[1] - h0[1], b0[2] - h0[2]}, Box{b1[0] - h0[0], b1[1] - h0[1], b1[2] - h0[2]}};
  {
    const Volume v = io::read_ome_zarr_region(image, 0, p.volume, h0, h1);
    segment::FrozenBlockReport br;
    l = segment::segment_block_frozen(v, h0, fz, p.segment.threads, &own, &br);
    for (std::size_t k = 0; k < br.changed.size(); ++k) changed[k] += br.changed[k];
  }
  const Box m{b1[0] - b0[0], b1[1] - b0[1], b1[2] - b0[2]};
  std::vector<uint16_t> interior(static_cast<std::size_t>(m[0] * m[1] * m[2]));
  for (int64_t z = 0; z < m[2]; ++z)
    for (int64_t y = 0; y < m[1]; ++y) {
      const uint8_t* src = l.data() + ((own[0][2] + z) * n[1] + own[0][1] + y) * n[0] + own[0][0];
      uint16_t* dst = interior.data() + (z * m[1] + y) * m[0];
      std::copy(src, src + m[0], dst);
    }
  std::vector<uint8_t>().swap(l);
  writer.write_region(b0, b1, interior);
}

// The speck merge over level 0 of the store, a block at a time (blocks of whole chunks, smaller than
// phase 2's: the merge holds about kMergeBytesPerVoxel per voxel of each block in flight, one per thread).
segment::MergeSegmentsReport merge_store(io::OmeLabelWriter& writer, const StreamedSegmentParams& p, const Box& dims, int classes,
                                         int64_t min_voxels, int64_t chunk, int64_t side, uint64_t budget, Box& merge_block) {
  segment::LabelBlocks lb;
  lb.dims = dims;
  const int threads = p.segment.threads > 0 ? p.segment.threads : int(std::max(1u, std::thread::hardware_concurrency()));
  int64_t mside = chunk;
  while (mside < side && std::pow(double(mside + chunk), 3) * kMergeBytesPerVoxel * threads <= double(budget)) mside += chunk;
  lb.block = {std::min(mside, dims[0]), std::min(mside, dims[1]), std::min(mside, dims[2])};
  merge_block = lb.block;
  lb.read = [&](const Box& lo, const Box& hi, std::span<uint8_t> out) {
    std::vector<uint16_t> v(out.size());
    writer.read_region(lo, hi, v);
    std::copy(v.begin(), v.end(), out.begin());
  };
  lb.write = [&](const Box& lo, const Box& hi, std::span<const uint8_t> data) {
    const std::vector<uint16_t> v(data.begin(), data.end());
    writer.write_region(lo, hi, v);
  };
  return segment::merge_small_segments_blocks(lb, classes, min_voxels, 4, p.segment.threads);
}

// Voxels per label 0 .. classes − 1 of level 0, read a block at a time.
std::vector<int64_t> count_classes(const io::OmeLabelWriter& writer, const BlockGrid& bg, int classes) {
  std::vector<int64_t> counts(static_cast<std::size_t>(classes), 0);
  for (int64_t t = 0; t < bg.size(); ++t) {
    const Box b0 = bg.begin(t), b1 = bg.end(t);
    std::vector<uint16_t> v(static_cast<std::size_t>((b1[0] - b0[0]) * (b1[1] - b0[1]) * (b1[2] - b0[2])));
    writer.read_region(b0, b1, v);
    for (const uint16_t x : v)
      if (x < counts.size()) ++counts[x];
  }
  return counts;
}

// FNV-1a over the exact bytes of everything phase 2 takes from phase 1: the frozen globals, the stride
// and the sample's dims. 62 bits, so that min and max over the ranks compare it exactly.
int64_t phase1_hash(const segment::FrozenSegmentation& f, int stride, const Box& sample_dims) {
  uint64_t h = 1469598103934665603ull;
  const auto eat = [&h](const void* data, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  };
  const auto value = [&eat](const auto& v) { eat(&v, sizeof v); };
  const auto vec = [&eat, &value](const auto& v) {
    value(v.size());
    eat(v.data(), v.size() * sizeof v[0]);
  };
  value(static_cast<int>(f.method));
  value(f.omega), value(f.lo), value(f.hi), value(f.filter_weight), value(f.lambda);
  vec(f.centroids), vec(f.offsets), value(f.field.degree), vec(f.field.terms), vec(f.field.coefficients);
  value(f.extent), value(f.g_max), value(f.sweeps), value(stride), value(sample_dims);
  return static_cast<int64_t>(h >> 2);
}

// Phase 1 ran on every rank: its results must be the same bits everywhere, or the blocks would disagree
// at their seams. Throws AgreedError(Internal) on every rank when they are not.
void check_same_globals(Communicator& world, int64_t hash) {
  if (world.size() == 1) return;
  if (world.max(hash) != world.min(hash))
    throw AgreedError(ErrorKind::Internal,
                      fmt::format("streamed segmentation: phase 1 gave different frozen globals on the {} ranks (the sample "
                                  "segmentation must be deterministic); nothing was written",
                                  world.size()));
}

}  // namespace

uint64_t in_memory_segment_bytes(int64_t voxels) { return static_cast<uint64_t>(double(voxels) * 7.5 + 64e6); }

StreamedSegmentReport segment_streamed(const io::OmeImage& image, const std::filesystem::path& labels,
                                       const StreamedSegmentParams& p) {
  const core::Stopwatch clock, lap_clock;
  core::Stopwatch lap;
  SingleProcess single;
  Communicator& world = p.world ? *p.world : single;
  const bool lead = world.rank() == 0;
  StreamedSegmentReport r;
  const Grid full = image.grid(0);
  r.dims = full.dims;
  r.ranks = world.size();
  const auto say = [&](double fraction, const std::string& s) {
    if (p.progress) p.progress(fraction, s);
  };
  // The same limit on every rank (the smallest), so that all choose the same stride and blocks.
  const uint64_t own_limit = p.memory_limit ? p.memory_limit : io::available_memory() / uint64_t(std::max(1, world.local_size()));
  const uint64_t limit = static_cast<uint64_t>(world.min(static_cast<int64_t>(std::min<uint64_t>(own_limit, INT64_MAX))));
  r.memory_limit = limit;
  const double budget_d = double(limit) - kBaselineBytes;  // what the blocks, the sample and the merge may use
  const int64_t chunk = std::max({p.write.chunks[0], p.write.chunks[1], p.write.chunks[2], int64_t{1}});
  // The label store first (rank 0 owns it, the others attach): an output that cannot be written is
  // refused before any work.
  std::unique_ptr<io::OmeLabelWriter> writer;
  on_every_rank(world, [&] {
    if (p.sample_voxels < 4096) fail(ErrorKind::InvalidInput, "streamed segmentation: the sample must hold at least 4096 voxels");
    if (p.segment.classes > 15) fail(ErrorKind::InvalidInput, "--classes: a streamed segmentation takes at most 15 classes");
    if (!(budget_d > 0))
      fail(ErrorKind::InvalidInput, fmt::format("--memory-limit: {:.0f} MB is below the {:.0f} MB the process needs before any voxel",
                                                double(limit) / 1e6, kBaselineBytes / 1e6));
    if (p.volume < 0 || p.volume >= image.volume_count())
      fail(ErrorKind::InvalidInput, fmt::format("--volume {}: the image has {} volume{}", p.volume, image.volume_count(),
                                                image.volume_count() == 1 ? "" : "s"));
    if (lead) writer = std::make_unique<io::OmeLabelWriter>(full, DataType::UInt8, labels, p.write);
  });
  if (world.size() > 1) {
    const std::string tmp = world.broadcast(lead ? writer->temporary().string() : std::string(), 0);
    on_every_rank(world, [&] {
      if (!lead) writer = io::OmeLabelWriter::attach(tmp, full, DataType::UInt8, p.write);
    });
  }
  const auto budget = static_cast<uint64_t>(budget_d);

  // Phase 1: the globals, from a strided sample, on every rank.
  // The sample is segmented in memory at about 8 bytes per voxel (16 while it is read as float).
  const int64_t sample_cap = std::max<int64_t>(4096, std::min<int64_t>(p.sample_voxels, static_cast<int64_t>(budget / 16)));
  r.stride = sample_stride(full.dims, sample_cap);
  segment::FrozenSegmentation fz;
  on_every_rank(world, [&] {
    say(0.0, fmt::format("phase 1: sampling every {} voxel{} of {}x{}x{}", r.stride, r.stride > 1 ? "s" : "", full.dims[0],
                         full.dims[1], full.dims[2]));
    Volume sample = read_sample(image, p.volume, r.stride, full.dims, 256);
    r.sample_dims = sample.grid.dims;
    const Grid sample_grid = sample.grid;
    const segment::SegmentResult s = segment::segment_volume(std::move(sample), nullptr, p.segment);
    r.sample = s.report;
    fz = segment::frozen_from_run(s, sample_grid, r.stride, p.sweeps);
  });
  check_same_globals(world, phase1_hash(fz, r.stride, r.sample_dims));
  r.frozen = fz;
  r.halo = segment::frozen_halo(fz);
  r.seconds_sample = lap.lap();
  say(0.1, fmt::format("phase 1: {} iterations on {}x{}x{} in {:.1f} s; halo {} voxels", r.sample.iterations, r.sample_dims[0],
                       r.sample_dims[1], r.sample_dims[2], r.seconds_sample, r.halo));

  // Phase 2: blocks with their halo, frozen, into level 0 of the label store; block t on rank t mod N.
  on_every_rank(world, [&] { r.block = block_shape(p, full.dims, chunk, r.halo, budget); });
  const int64_t side = std::max({r.block[0], r.block[1], r.block[2]});
  const BlockGrid bg(full.dims, r.block);
  r.blocks = bg.size();
  r.changed.assign(static_cast<std::size_t>(fz.sweeps), 0);
  r.rank_blocks.assign(static_cast<std::size_t>(world.size()), 0);
  on_every_rank(world, [&] {
    const int64_t mine = (r.blocks - world.rank() + world.size() - 1) / world.size();
    int64_t& done = r.rank_blocks[static_cast<std::size_t>(world.rank())];
    for (int64_t t = world.rank(); t < r.blocks; t += world.size()) {
      segment_one_block(image, p, fz, bg, r.halo, t, *writer, r.changed);
      ++done;
      say(0.1 + 0.7 * double(done) / double(mine),
          world.size() == 1 ? fmt::format("phase 2: block {}/{} ({:.1f} s)", done, r.blocks, lap_clock.seconds())
                            : fmt::format("phase 2: block {}/{} on rank {} ({}/{} of its own, {:.1f} s)", t + 1, r.blocks,
                                          world.rank(), done, mine, lap_clock.seconds()));
    }
  });
  world.allreduce_sum(r.changed);  // each voxel is owned by one block, so the sums are the one-process counts
  world.allreduce_sum(r.rank_blocks);
  r.seconds_blocks = lap.lap();

  // Rank 0 alone: the speck merge over the store, the class counts, the pyramid and the rename into place.
  r.min_segment_voxels = p.segment.min_segment_voxels > 0 ? p.segment.min_segment_voxels : segment::default_min_segment(full);
  r.class_voxels.assign(static_cast<std::size_t>(fz.classes()), 0);
  on_every_rank(world, [&] {
    if (!lead) return;
    if (p.segment.merge) {
      say(0.8, fmt::format("merging components of fewer than {} voxels", r.min_segment_voxels));
      r.merge = merge_store(*writer, p, full.dims, fz.classes(), r.min_segment_voxels, chunk, side, budget, r.merge_block);
    }
    r.seconds_merge = lap.lap();
    r.class_voxels = count_classes(*writer, bg, fz.classes());
    say(0.9, "writing the pyramid");
    writer->commit();
    r.seconds_write = lap.lap();
  });
  // Every rank learns what rank 0 found.
  std::vector<int64_t> shared{r.merge.components, r.merge.merged_segments, r.merge.merged_voxels, r.merge.passes};
  shared.insert(shared.end(), r.class_voxels.begin(), r.class_voxels.end());
  if (!lead) std::fill(shared.begin(), shared.end(), 0);
  world.allreduce_sum(shared);
  r.merge.components = shared[0], r.merge.merged_segments = shared[1], r.merge.merged_voxels = shared[2];
  r.merge.passes = static_cast<int>(shared[3]);
  std::copy(shared.begin() + 4, shared.end(), r.class_voxels.begin());
  for (const int64_t c : r.class_voxels) r.class_volumes_mm3.push_back(double(c) * full.voxel_volume());
  r.seconds = clock.seconds();
  return r;
}

nlohmann::json streamed_segment_report_json(const StreamedSegmentReport& r) {
  using nlohmann::json;
  const auto& f = r.frozen;
  json frozen = {{"method", to_string(f.method)},
                 {"classes", f.classes()},
                 {"omega", f.omega},
                 {"intensity_lo", f.lo},
                 {"intensity_hi", f.hi},
                 {"noise_filter_weight", f.filter_weight},
                 {"lambda", f.lambda},
                 {"centroids", f.centroids},
                 {"offsets", f.offsets},
                 {"bias_degree", f.field.fitted() ? f.field.degree : 0},
                 {"bias_coefficients", f.field.coefficients},
                 {"bias_extent", f.extent},
                 {"g_max", f.g_max},
                 {"sweeps", f.sweeps}};
  json j;
  j["streamed"] = {{"dims", r.dims},
                   {"sample_stride", r.stride},
                   {"sample_dims", r.sample_dims},
                   {"halo", r.halo},
                   {"block", r.block},
                   {"blocks", r.blocks},
                   {"ranks", r.ranks},
                   {"blocks_per_rank", r.rank_blocks},
                   {"merge_block", r.merge_block},
                   {"memory_limit_bytes", r.memory_limit},
                   {"changed_per_sweep", r.changed},
                   {"frozen", frozen},
                   {"merge", {{"min_segment_voxels", r.min_segment_voxels},
                              {"components", r.merge.components},
                              {"merged_segments", r.merge.merged_segments},
                              {"merged_voxels", r.merge.merged_voxels},
                              {"passes", r.merge.passes}}},
                   {"seconds", {{"sample", r.seconds_sample},
                                {"blocks", r.seconds_blocks},
                                {"merge", r.seconds_merge},
                                {"write", r.seconds_write},
                                {"total", r.seconds}}}};
  j["sample"] = segment_report_json(r.sample);
  j["class_voxels"] = r.class_voxels;
  j["class_volumes_mm3"] = r.class_volumes_mm3;
  j["seconds"] = r.seconds;
  return j;
}

}  // namespace hewmesh::pipeline
