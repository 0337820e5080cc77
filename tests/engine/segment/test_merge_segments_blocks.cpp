// Step (4) on a blocked volume: merge_small_segments_blocks gives merge_small_segments' labels and report.
#include <catch2/catch.hpp>
#include <hewmesh/error.h>
#include <hewmesh/segment/merge_segments.h>
#include <hewmesh/segment/merge_segments_blocks.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

using namespace hewmesh;
using segment::LabelBlocks;
using segment::MergeSegmentsReport;
using Index3 = std::array<int64_t, 3>;

namespace {

// A volume in memory behind the LabelBlocks callbacks, which check that every call names one whole block of
// the tiling and count the reads, the writes and the writes that change nothing.
struct BlockedVolume {
  Index3 dims, block;
  std::vector<uint8_t> data;
  int64_t reads = 0, writes = 0, unchanged_writes = 0, bad_calls = 0;

  int64_t index(int64_t x, int64_t y, int64_t z) const { return x + dims[0] * (y + dims[1] * z); }
  bool whole_block(const Index3& b, const Index3& e) const {
    for (int a = 0; a < 3; ++a)
      if (b[a] % block[a] != 0 || b[a] >= dims[a] || e[a] != std::min(b[a] + block[a], dims[a])) return false;
    return true;
  }
  template <class F>
  void for_block(const Index3& b, const Index3& e, F&& f) const {
    std::size_t k = 0;
    for (int64_t z = b[2]; z < e[2]; ++z)
      for (int64_t y = b[1]; y < e[1]; ++y)
        for (int64_t x = b[0]; x < e[0]; ++x) f(std::size_t(index(x, y, z)), k++);
  }
  LabelBlocks view() {
    LabelBlocks v;
    v.dims = dims;
    v.block = block;
    v.read = [this](const Index3& b, const Index3& e, std::span<uint8_t> out) {
      ++reads;
      if (!whole_block(b, e) || int64_t(out.size()) != (e[0] - b[0]) * (e[1] - b[1]) * (e[2] - b[2])) {
        ++bad_calls;
        return;
      }
      for_block(b, e, [&](std::size_t i, std::size_t k) { out[k] = data[i]; });
    };
    v.write = [this](const Index3& b, const Index3& e, std::span<const uint8_t> in) {
      ++writes;
      if (!whole_block(b, e) || int64_t(in.size()) != (e[0] - b[0]) * (e[1] - b[1]) * (e[2] - b[2])) {
        ++bad_calls;
        return;
      }
      bool changed = false;
      for_block(b, e, [&](std::size_t i, std::size_t k) {
        changed = changed || data[i] != in[k];
        data[i] = in[k];
      });
      if (!changed) ++unchanged_writes;
    };
    return v;
  }
};

// Random label blobs: a random background per 6³ cell, boxes and balls of random labels and sizes, and
// scattered single-voxel specks, so that components of every size cross the block faces.
std::vector<uint8_t> random_blobs(const Index3& d, int classes, uint32_t seed) {
  std::mt19937 rng(seed);
  auto uniform = [&](int64_t lo, int64_t hi) { return std::uniform_int_distribution<int64_t>(lo, hi)(rng); };
  std::vector<uint8_t> l(std::size_t(d[0] * d[1] * d[2]));
  const auto at = [&](int64_t x, int64_t y, int64_t z) -> uint8_t& { return l[std::size_t(x + d[0] * (y + d[1] * z))]; };
  std::vector<uint8_t> cell(std::size_t(((d[0] + 5) / 6) * ((d[1] + 5) / 6) * ((d[2] + 5) / 6)));
  for (auto& c : cell) c = uint8_t(uniform(0, classes - 1));
  for (int64_t z = 0; z < d[2]; ++z)
    for (int64_t y = 0; y < d[1]; ++y)
      for (int64_t x = 0; x < d[0]; ++x)
        at(x, y, z) = cell[std::size_t(x / 6 + ((d[0] + 5) / 6) * (y / 6 + ((d[1] + 5) / 6) * (z / 6)))];
  const int64_t n = d[0] * d[1] * d[2];
  for (int64_t s = 0; s < 4 + n / 300; ++s) {
    const int64_t c[3] = {uniform(0, d[0] - 1), uniform(0, d[1] - 1), uniform(0, d[2] - 1)};
    const int64_t r = uniform(0, 4);
    const auto lab = uint8_t(uniform(0, classes - 1));
    const bool ball = uniform(0, 1) == 1;
    for (int64_t z = std::max<int64_t>(0, c[2] - r); z <= std::min(d[2] - 1, c[2] + r); ++z)
      for (int64_t y = std::max<int64_t>(0, c[1] - r); y <= std::min(d[1] - 1, c[1] + r); ++y)
        for (int64_t x = std::max<int64_t>(0, c[0] - r); x <= std::min(d[0] - 1, c[0] + r); ++x)
          if (!ball || (x - c[0]) * (x - c[0]) + (y - c[1]) * (y - c[1]) + (z - c[2]) * (z - c[2]) <= r * r)
            at(x, y, z) = lab;
  }
  for (int64_t s = 0; s < n / 40; ++s) at(uniform(0, d[0] - 1), uniform(0, d[1] - 1), uniform(0, d[2] - 1)) = uint8_t(uniform(0, classes - 1));
  return l;
}

MergeSegmentsReport merge_in_memory(const Index3& dims, std::vector<uint8_t>& labels, int classes, int64_t min_voxels,
                                    int max_passes) {
  const Grid g = Grid::axis_aligned(dims, {1, 1, 1});
  return segment::merge_small_segments(g, labels, segment::ClusterFlags{}, classes, min_voxels, max_passes);
}

// Runs both merges on `labels` and checks that labels and every report field agree. Returns the blocked run.
BlockedVolume check_same_as_in_memory(const Index3& dims, const Index3& block, const std::vector<uint8_t>& labels,
                                      int classes, int64_t min_voxels, int max_passes, int threads = 1) {
  std::vector<uint8_t> expected = labels;
  const MergeSegmentsReport want = merge_in_memory(dims, expected, classes, min_voxels, max_passes);
  BlockedVolume v{dims, block, labels};
  const MergeSegmentsReport got = segment::merge_small_segments_blocks(v.view(), classes, min_voxels, max_passes, threads);
  INFO("dims " << dims[0] << "x" << dims[1] << "x" << dims[2] << ", blocks " << block[0] << "x" << block[1] << "x"
               << block[2] << ", classes " << classes << ", min_voxels " << min_voxels << ", max_passes "
               << max_passes << ", threads " << threads);
  CHECK(v.bad_calls == 0);
  CHECK(v.unchanged_writes == 0);
  CHECK(got.components == want.components);
  CHECK(got.merged_segments == want.merged_segments);
  CHECK(got.merged_voxels == want.merged_voxels);
  CHECK(got.passes == want.passes);
  CHECK(v.data == expected);
  return v;
}

}  // namespace

TEST_CASE("blocked merge gives the in-memory labels and report on random blob volumes", "[segment][merge][blocks]") {
  struct Case {
    Index3 dims, block;
  };
  const Case cases[] = {
      {{37, 29, 23}, {8, 16, 5}},    // no size a multiple of the block
      {{37, 29, 23}, {37, 29, 23}},  // one block: the whole volume
      {{37, 29, 23}, {64, 8, 64}},   // blocks larger than the volume along x and z
      {{37, 29, 3}, {10, 7, 3}},     // slabs
      {{37, 29, 3}, {6, 5, 1}},      // slabs one voxel thick
      {{16, 16, 16}, {4, 4, 4}},     // exact multiples
      {{6, 5, 4}, {1, 1, 1}},        // one voxel a block
      {{9, 7, 5}, {2, 3, 1}},
  };
  uint32_t seed = 1;
  int changed = 0;
  for (const Case& c : cases)
    for (int classes = 2; classes <= 5; ++classes)
      for (const int64_t min_voxels : {2, 5, 30, 200})
        for (const int max_passes : {1, 4}) {
          const std::vector<uint8_t> labels = random_blobs(c.dims, classes, seed++);
          const BlockedVolume v =
              check_same_as_in_memory(c.dims, c.block, labels, classes, min_voxels, max_passes, 1 + int(seed % 3));
          changed += v.data != labels;
        }
  CHECK(changed > 100);  // the comparison saw merges, not only untouched volumes
}

TEST_CASE("blocked merge of random voxel noise equals the in-memory merge at any thread count", "[segment][merge][blocks]") {
  const Index3 dims{23, 19, 17};
  std::mt19937 rng(7);
  std::vector<uint8_t> labels(std::size_t(dims[0] * dims[1] * dims[2]));
  for (auto& l : labels) l = uint8_t(std::uniform_int_distribution<int>(0, 2)(rng));
  for (const int threads : {0, 1, 2, 5})
    for (const int64_t min_voxels : {2, 4, 50, 5000}) check_same_as_in_memory(dims, {5, 6, 4}, labels, 3, min_voxels, 4, threads);
}

TEST_CASE("a speck inside a speck across block faces needs two passes and ends in the surrounding label", "[segment][merge][blocks]") {
  const Index3 dims{20, 20, 20};
  BlockedVolume v{dims, {6, 7, 5}, std::vector<uint8_t>(8000, 0)};
  for (int64_t z = 0; z < 20; ++z)
    for (int64_t y = 0; y < 20; ++y)
      for (int64_t x = 0; x < 2; ++x) {
        v.data[std::size_t(v.index(x, y, z))] = 1;       // the largest component of label 1
        v.data[std::size_t(v.index(18 + x, y, z))] = 2;  // the largest of label 2
      }
  for (int64_t z = 8; z < 13; ++z)  // a 5³ cube of 1 astride block faces ...
    for (int64_t y = 8; y < 13; ++y)
      for (int64_t x = 4; x < 9; ++x) v.data[std::size_t(v.index(x, y, z))] = 1;
  v.data[std::size_t(v.index(6, 10, 10))] = 2;  // ... around a speck of 2
  const std::vector<uint8_t> start = v.data;
  const std::size_t centre = std::size_t(v.index(6, 10, 10)), cube = std::size_t(v.index(4, 8, 8));

  MergeSegmentsReport r = segment::merge_small_segments_blocks(v.view(), 3, 200, 1);
  CHECK(r.passes == 1);
  CHECK(r.merged_segments == 2);
  CHECK(v.data[cube] == 0);
  CHECK(v.data[centre] == 1);  // the speck took the cube's label, the cube the background's
  check_same_as_in_memory(dims, v.block, start, 3, 200, 1);

  v.data = start;
  r = segment::merge_small_segments_blocks(v.view(), 3, 200, 4);
  CHECK(r.passes == 3);
  CHECK(r.merged_segments == 3);
  CHECK(r.merged_voxels == 125 + 1);
  CHECK(v.data[centre] == 0);
  check_same_as_in_memory(dims, v.block, start, 3, 200, 4);
  check_same_as_in_memory(dims, v.block, start, 3, 200, 2);
}

TEST_CASE("a label of only small components keeps its first one in scan order when sizes tie", "[segment][merge][blocks]") {
  const Index3 dims{12, 12, 12}, block{5, 5, 5};
  std::vector<uint8_t> base(1728, 0);
  const auto at = [&](std::vector<uint8_t>& l, int64_t x, int64_t y, int64_t z) -> uint8_t& {
    return l[std::size_t(x + 12 * (y + 12 * z))];
  };
  for (int64_t x = 0; x < 12; ++x)
    for (int64_t y = 0; y < 12; ++y) at(base, x, y, 11) = 2;  // a large label 2 on top

  // Rod A astride an x block face (first voxel (3, 1, 1)), rod B inside one block later in scan order.
  std::vector<uint8_t> joined_first = base;
  for (int64_t x = 3; x < 6; ++x) at(joined_first, x, 1, 1) = 1;
  for (int64_t x = 6; x < 9; ++x) at(joined_first, x, 7, 7) = 1;
  at(joined_first, 1, 7, 2) = 1;  // and a smaller one
  BlockedVolume v = check_same_as_in_memory(dims, block, joined_first, 3, 10, 4);
  CHECK(at(v.data, 4, 1, 1) == 1);
  CHECK(at(v.data, 7, 7, 7) == 0);
  CHECK(at(v.data, 1, 7, 2) == 0);

  // Rod B inside one block first in scan order, rod A astride a z block face later.
  std::vector<uint8_t> inside_first = base;
  for (int64_t x = 6; x < 9; ++x) at(inside_first, x, 1, 1) = 1;
  for (int64_t z = 3; z < 6; ++z) at(inside_first, 2, 2, z) = 1;
  v = check_same_as_in_memory(dims, block, inside_first, 3, 10, 4);
  CHECK(at(v.data, 7, 1, 1) == 1);
  CHECK(at(v.data, 2, 2, 4) == 0);

  // Two rods astride block faces, equal in size: the first in scan order stays.
  std::vector<uint8_t> both_joined = base;
  for (int64_t y = 3; y < 7; ++y) at(both_joined, 8, y, 3) = 1;   // first voxel (8, 3, 3)
  for (int64_t x = 3; x < 7; ++x) at(both_joined, x, 8, 3) = 1;   // first voxel (3, 8, 3): later
  v = check_same_as_in_memory(dims, block, both_joined, 3, 10, 4);
  CHECK(at(v.data, 8, 5, 3) == 1);
  CHECK(at(v.data, 5, 8, 3) == 0);
}

TEST_CASE("a component snaking across many blocks is one component", "[segment][merge][blocks]") {
  const Index3 dims{40, 40, 10}, block{4, 4, 4};
  std::vector<uint8_t> labels(16000, 0);
  const auto at = [&](int64_t x, int64_t y, int64_t z) -> uint8_t& { return labels[std::size_t(x + 40 * (y + 40 * z))]; };
  for (int64_t x = 0; x < 40; ++x)
    for (int64_t y = 0; y < 40; ++y) at(x, y, 0) = 1;  // the largest component of label 1
  // A serpentine of 1 at z = 5: rows y = 1, 3, ..., 37 from x = 1 to 38, joined at alternate ends, so that
  // each block holds pieces that meet only in other blocks.
  int64_t snake = 0;
  for (int64_t y = 1; y <= 37; y += 2) {
    for (int64_t x = 1; x <= 38; ++x, ++snake) at(x, y, 5) = 1;
    if (y + 2 <= 37) {
      at(((y - 1) / 2) % 2 == 0 ? 38 : 1, y + 1, 5) = 1;
      ++snake;
    }
  }
  // A serpentine of 2 at z = 8, its label's only component.
  for (int64_t y = 1; y <= 37; y += 4) {
    for (int64_t x = 1; x <= 38; ++x) at(x, y, 8) = 2;
    if (y + 4 <= 37)
      for (int64_t k = 1; k < 4; ++k) at(((y - 1) / 4) % 2 == 0 ? 38 : 1, y + k, 8) = 2;
  }
  std::vector<uint8_t> expected = labels;
  const MergeSegmentsReport want = merge_in_memory(dims, expected, 3, snake + 1, 4);
  REQUIRE(want.components == 4);
  BlockedVolume v = check_same_as_in_memory(dims, block, labels, 3, snake + 1, 4);
  CHECK(v.data[std::size_t(3 + 40 * (1 + 40 * 5))] == 0);  // the snake of 1 merged, as one segment
  CHECK(v.data[std::size_t(3 + 40 * (1 + 40 * 8))] == 2);  // the snake of 2 is its label's largest
  BlockedVolume kept = check_same_as_in_memory(dims, block, labels, 3, snake, 4);
  CHECK(kept.data == labels);  // at its own size the snake of 1 stays
  CHECK(kept.writes == 0);
}

TEST_CASE("blocks whose labels do not change are neither written nor read a second time", "[segment][merge][blocks]") {
  const Index3 dims{30, 30, 30}, block{10, 10, 10};
  std::vector<uint8_t> labels(27000, 0);
  for (std::size_t i = 13500; i < 27000; ++i) labels[i] = 1;  // two halves along z
  labels[std::size_t(5 + 30 * (5 + 30 * 5))] = 1;             // one speck, inside block (0, 0, 0)
  labels[std::size_t(20 + 30 * (9 + 30 * 20))] = 0;           // one in block (2, 0, 2) on its face with (2, 1, 2)
  BlockedVolume v = check_same_as_in_memory(dims, block, labels, 2, 5, 4);
  CHECK(v.writes == 2);
  CHECK(v.reads == 27 * 2 + 2);  // pass 1: every block, then the two that change; pass 2: every block
  labels[std::size_t(20 + 30 * (9 + 30 * 20))] = 1;
  labels[std::size_t(5 + 30 * (5 + 30 * 5))] = 0;
  v = check_same_as_in_memory(dims, block, labels, 2, 5, 4);
  CHECK(v.writes == 0);
  CHECK(v.reads == 27);
}

TEST_CASE("blocked merge with min_voxels of 1 or less reads nothing and bad labels throw", "[segment][merge][blocks]") {
  BlockedVolume v{{4, 4, 4}, {2, 2, 2}, std::vector<uint8_t>(64, 0)};
  v.data[5] = 1;
  const MergeSegmentsReport r = segment::merge_small_segments_blocks(v.view(), 2, 1);
  CHECK(r.components == 0);
  CHECK(r.passes == 0);
  CHECK(v.reads == 0);
  v.data[7] = 3;
  CHECK_THROWS_AS(segment::merge_small_segments_blocks(v.view(), 2, 5), Error);
  LabelBlocks bad = v.view();
  bad.block = {0, 2, 2};
  CHECK_THROWS_AS(segment::merge_small_segments_blocks(bad, 4, 5), Error);
}

// Run by hand: `test_engine "[merge_blocks_bench]"`. Prints the times of both merges on 256³ random labels.
TEST_CASE("blocked merge time on 256^3 random labels with 64^3 blocks", "[.bench][merge_blocks_bench]") {
  const Index3 dims{256, 256, 256};
  std::mt19937 rng(3);
  std::vector<uint8_t> labels(std::size_t(256 * 256 * 256));
  for (auto& l : labels) l = uint8_t(std::uniform_int_distribution<int>(0, 3)(rng));
  for (const int64_t min_voxels : {10, 1000}) {
    std::vector<uint8_t> expected = labels;
    auto t0 = std::chrono::steady_clock::now();
    const MergeSegmentsReport want = merge_in_memory(dims, expected, 4, min_voxels, 4);
    auto t1 = std::chrono::steady_clock::now();
    for (const int threads : {1, 0}) {
      BlockedVolume v{dims, {64, 64, 64}, labels};
      auto t2 = std::chrono::steady_clock::now();
      const MergeSegmentsReport got = segment::merge_small_segments_blocks(v.view(), 4, min_voxels, 4, threads);
      auto t3 = std::chrono::steady_clock::now();
      std::printf("min_voxels %lld: in memory %.2f s, blocked (threads %d) %.2f s; %lld components, %lld merged, "
                  "%d passes\n",
                  static_cast<long long>(min_voxels), std::chrono::duration<double>(t1 - t0).count(), threads,
                  std::chrono::duration<double>(t3 - t2).count(), static_cast<long long>(want.components),
                  static_cast<long long>(want.merged_segments), want.passes);
      CHECK(got.merged_segments == want.merged_segments);
      CHECK(v.data == expected);
    }
  }
}
