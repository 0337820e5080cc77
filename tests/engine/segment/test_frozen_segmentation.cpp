// The frozen segmentation (frozen_segmentation.h): a block read with frozen_halo voxels of halo gives, on
// its interior, exactly the labels of the whole volume; the frozen globals come from a run on the volume
// or on a strided sample of it, with the bias field in the full volume's frame.
#include <catch2/catch.hpp>
#include <hewmesh/error.h>
#include <hewmesh/segment/brain_phantom.h>
#include <hewmesh/segment/frozen_segmentation.h>
#include <hewmesh/segment/merge_segments.h>
#include <hewmesh/segment/segment.h>

#include <algorithm>
#include <array>
#include <random>

using namespace hewmesh;
using Box = std::array<int64_t, 3>;

namespace {

Volume brain(const Box& dims, double noise, double inu, uint64_t seed = 3) {
  segment::BrainPhantomParams bp;
  bp.dims = dims;
  bp.noise_percent = noise;
  bp.inu_percent = inu;
  bp.seed = seed;
  Volume v(Grid::axis_aligned(dims, {1, 1, 1}));
  for (int64_t z = 0; z < dims[2]; ++z)
    for (int64_t y = 0; y < dims[1]; ++y)
      for (int64_t x = 0; x < dims[0]; ++x) v.at(x, y, z) = segment::brain_phantom_intensity(bp, x, y, z);
  return v;
}

// Every s-th voxel of v from voxel 0.
Volume strided(const Volume& v, int s) {
  const Box d = v.grid.dims, n{(d[0] + s - 1) / s, (d[1] + s - 1) / s, (d[2] + s - 1) / s};
  Volume out(Grid::axis_aligned(n, {double(s), double(s), double(s)}));
  for (int64_t z = 0; z < n[2]; ++z)
    for (int64_t y = 0; y < n[1]; ++y)
      for (int64_t x = 0; x < n[0]; ++x) out.at(x, y, z) = v.at(x * s, y * s, z * s);
  return out;
}

Volume crop(const Volume& v, const Box& lo, const Box& hi) {
  Volume out(Grid::axis_aligned({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]}, {1, 1, 1}));
  for (int64_t z = lo[2]; z < hi[2]; ++z)
    for (int64_t y = lo[1]; y < hi[1]; ++y)
      for (int64_t x = lo[0]; x < hi[0]; ++x) out.at(x - lo[0], y - lo[1], z - lo[2]) = v.at(x, y, z);
  return out;
}

segment::SegmentParams defaults() {
  segment::SegmentParams p;
  p.threads = 2;
  return p;
}

// The whole volume's frozen labels against blocks [b·side, (b+1)·side) read with `halo` voxels around them:
// the number of interior voxels that differ.
int64_t block_differences(const Volume& v, const segment::FrozenSegmentation& fz, const Box& side, int halo, int threads) {
  const std::vector<uint8_t> whole = segment::segment_block_frozen(v, {0, 0, 0}, fz, threads);
  const Box d = v.grid.dims;
  int64_t differ = 0;
  for (int64_t z0 = 0; z0 < d[2]; z0 += side[2])
    for (int64_t y0 = 0; y0 < d[1]; y0 += side[1])
      for (int64_t x0 = 0; x0 < d[0]; x0 += side[0]) {
        const Box b0{x0, y0, z0}, b1{std::min(d[0], x0 + side[0]), std::min(d[1], y0 + side[1]), std::min(d[2], z0 + side[2])};
        Box h0, h1;
        for (int a = 0; a < 3; ++a) {
          h0[a] = std::max<int64_t>(0, b0[a] - halo);
          h1[a] = std::min(d[a], b1[a] + halo);
        }
        const std::vector<uint8_t> l = segment::segment_block_frozen(crop(v, h0, h1), h0, fz, threads);
        const int64_t nx = h1[0] - h0[0], ny = h1[1] - h0[1];
        for (int64_t z = b0[2]; z < b1[2]; ++z)
          for (int64_t y = b0[1]; y < b1[1]; ++y)
            for (int64_t x = b0[0]; x < b1[0]; ++x)
              differ += l[std::size_t((x - h0[0]) + nx * ((y - h0[1]) + ny * (z - h0[2])))] != whole[std::size_t(v.grid.index(x, y, z))];
      }
  return differ;
}

}  // namespace

TEST_CASE("frozen segmentation: blocks with the halo equal the whole volume, bias field and filter on", "[segment][frozen]") {
  // 9% noise turns the noise filter on; 40% non-uniformity makes the field fitted.
  const Volume v = brain({81, 73, 67}, 9, 40);
  segment::SegmentParams p = defaults();
  p.bias_select = false;  // the field forced on: the sample is too small for the selection to keep it
  const segment::SegmentResult run = segment::segment_volume(strided(v, 2), nullptr, p);
  const segment::FrozenSegmentation fz = segment::frozen_from_run(run, strided(v, 2).grid, 2, 6);
  INFO("bias " << run.report.bias_mode << " degree " << run.report.bias_degree << " iterations " << run.report.iterations);
  REQUIRE(fz.field.fitted());
  REQUIRE(fz.filter_weight > 0);
  REQUIRE(fz.offsets.size() == 4);
  CHECK(fz.extent[0] == 2.0 * 40);
  CHECK(fz.extent[2] == 2.0 * 33);
  const int halo = segment::frozen_halo(fz);
  CHECK(halo == 1 + 6);
  for (const Box side : {Box{24, 24, 24}, Box{81, 73, 5}, Box{7, 73, 67}, Box{32, 11, 19}}) {
    INFO("block " << side[0] << "x" << side[1] << "x" << side[2]);
    CHECK(block_differences(v, fz, side, halo, 2) == 0);
  }
  // The thread count does not change a block's labels.
  CHECK(segment::segment_block_frozen(v, {0, 0, 0}, fz, 1) == segment::segment_block_frozen(v, {0, 0, 0}, fz, 2));
}

TEST_CASE("frozen segmentation: a halo one voxel short of frozen_halo changes some interior labels", "[segment][frozen]") {
  // The halo is not larger than it needs to be on this volume: each sweep reaches one ring further.
  const Volume v = brain({48, 44, 40}, 6, 20, 5);
  const segment::SegmentResult run = segment::segment_volume(Volume(v), nullptr, defaults());
  const segment::FrozenSegmentation fz = segment::frozen_from_run(run, v.grid, 1, 4);
  const int halo = segment::frozen_halo(fz);
  CHECK(block_differences(v, fz, {12, 12, 12}, halo, 2) == 0);
  CHECK(block_differences(v, fz, {12, 12, 12}, 0, 2) > 0);
}

TEST_CASE("frozen segmentation: with the run's own globals it stays close to the run, and merging follows", "[segment][frozen]") {
  const Volume v = brain({64, 60, 52}, 3, 20, 9);
  const segment::SegmentResult run = segment::segment_volume(Volume(v), nullptr, defaults());
  const segment::FrozenSegmentation fz = segment::frozen_from_run(run, v.grid, 1, 8);
  const LabelVolume frozen = segment::segment_frozen(v, fz, run.report.min_segment_voxels, 2);
  int64_t same = 0;
  for (std::size_t i = 0; i < frozen.data.size(); ++i) same += frozen.data[i] == run.labels.data[i];
  // The same generators, field and offsets: only the iteration's path differs (the run's last partition
  // came from refits and the volume rounds, the frozen one from U_0 and eight sweeps).
  CHECK(double(same) / double(frozen.data.size()) > 0.99);
  // No component below the merge threshold is left but the largest of its label.
  std::vector<uint8_t> l(frozen.data.begin(), frozen.data.end());
  const segment::MergeSegmentsReport again = segment::merge_small_segments(v.grid, l, {}, 4, run.report.min_segment_voxels);
  CHECK(again.merged_segments == 0);
}

TEST_CASE("frozen segmentation: bad frozen globals are refused", "[segment][frozen]") {
  segment::FrozenSegmentation fz;
  fz.centroids = {0.1f, 0.5f, 0.9f};
  CHECK_NOTHROW(segment::validate_frozen(fz));
  auto bad = fz;
  bad.centroids = {0.5f, 0.1f};
  CHECK_THROWS_AS(segment::validate_frozen(bad), Error);
  bad = fz;
  bad.offsets = {0.0f};
  CHECK_THROWS_AS(segment::validate_frozen(bad), Error);
  bad = fz;
  bad.hi = bad.lo;
  CHECK_THROWS_AS(segment::validate_frozen(bad), Error);
  bad = fz;
  bad.centroids.assign(16, 0.5f);
  CHECK_THROWS_AS(segment::validate_frozen(bad), Error);
  bad = fz;
  bad.sweeps = -1;
  CHECK_THROWS_AS(segment::validate_frozen(bad), Error);
  Volume nan_block(Grid::axis_aligned({4, 4, 4}, {1, 1, 1}), 0.5f);
  nan_block.data[5] = std::numeric_limits<float>::quiet_NaN();
  CHECK_THROWS_AS(segment::segment_block_frozen(nan_block, {0, 0, 0}, fz, 1), Error);
}
