// Step (4): small isolated segments merge into the neighbour with the longest shared boundary.
#include <catch2/catch.hpp>
#include <hewmesh/segment/merge_segments.h>

#include <vector>

using namespace hewmesh;

TEST_CASE("a speck merges into the label it shares most faces with and large segments stay", "[segment][merge]") {
  Grid g = Grid::axis_aligned({12, 12, 12}, {1, 1, 1});
  const auto n = static_cast<std::size_t>(g.voxel_count());
  std::vector<uint8_t> l(n, 0), inside(n, 1);
  for (int z = 0; z < 12; ++z)
    for (int y = 0; y < 12; ++y)
      for (int x = 6; x < 12; ++x) l[static_cast<std::size_t>(g.index(x, y, z))] = 1;  // right half label 1
  l[static_cast<std::size_t>(g.index(2, 5, 5))] = 2;                                    // speck of 2 inside label 0
  l[static_cast<std::size_t>(g.index(6, 5, 5))] = 2;                                    // on the 0|1 interface: 5 faces of 1, 1 of 0
  for (int x = 0; x < 3; ++x) l[static_cast<std::size_t>(g.index(x, 0, 0))] = 2;           // a 3-voxel rod of 2 (largest of label 2)
  std::vector<uint8_t> before = l;
  segment::MergeSegmentsReport r = segment::merge_small_segments(g, l, inside, 3, 2);
  CHECK(r.merged_segments == 2);
  CHECK(l[static_cast<std::size_t>(g.index(2, 5, 5))] == 0);
  CHECK(l[static_cast<std::size_t>(g.index(6, 5, 5))] == 1);
  CHECK(l[static_cast<std::size_t>(g.index(1, 0, 0))] == 2);  // the largest component of a label is kept
  CHECK(r.merged_voxels == 2);
}

TEST_CASE("components at or above the size threshold and outside voxels are untouched", "[segment][merge]") {
  Grid g = Grid::axis_aligned({8, 8, 8}, {1, 1, 1});
  const auto n = static_cast<std::size_t>(g.voxel_count());
  std::vector<uint8_t> l(n, 0), inside(n, 1);
  for (int x = 0; x < 4; ++x) l[static_cast<std::size_t>(g.index(x, 3, 3))] = 1;
  for (int x = 0; x < 4; ++x) l[static_cast<std::size_t>(g.index(x, 6, 6))] = 1;  // two 4-voxel rods
  inside[0] = 0;
  l[0] = 1;
  std::vector<uint8_t> before = l;
  segment::MergeSegmentsReport r = segment::merge_small_segments(g, l, inside, 2, 4);
  CHECK(r.merged_segments == 0);
  CHECK(l == before);
  r = segment::merge_small_segments(g, l, inside, 2, 5);
  CHECK(r.merged_segments == 1);  // one rod merges, the other is the label's largest
}

namespace {

// The reference: 6-connected components by depth-first search in scan order, the rule of
// merge_small_segments applied once, all targets from the labels before the pass.
std::vector<uint8_t> merge_once_by_search(const Grid& g, std::vector<uint8_t> l, const std::vector<uint8_t>& inside,
                                          int classes, int64_t min_voxels) {
  const int64_t n = g.voxel_count(), nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
  std::vector<int32_t> comp(static_cast<std::size_t>(n), -1);
  std::vector<int64_t> size;
  std::vector<uint8_t> label;
  auto neighbours = [&](int64_t i, auto&& f) {
    const int64_t x = i % nx, y = (i / nx) % ny, z = i / (nx * ny);
    if (x > 0) f(i - 1);
    if (x + 1 < nx) f(i + 1);
    if (y > 0) f(i - nx);
    if (y + 1 < ny) f(i + nx);
    if (z > 0) f(i - nx * ny);
    if (z + 1 < nz) f(i + nx * ny);
  };
  for (int64_t s = 0; s < n; ++s) {
    if (!inside[std::size_t(s)] || comp[std::size_t(s)] >= 0) continue;
    const auto id = static_cast<int32_t>(size.size());
    std::vector<int64_t> stack{s};
    comp[std::size_t(s)] = id;
    int64_t count = 0;
    while (!stack.empty()) {
      const int64_t i = stack.back();
      stack.pop_back();
      ++count;
      neighbours(i, [&](int64_t j) {
        if (inside[std::size_t(j)] && comp[std::size_t(j)] < 0 && l[std::size_t(j)] == l[std::size_t(s)]) {
          comp[std::size_t(j)] = id;
          stack.push_back(j);
        }
      });
    }
    size.push_back(count);
    label.push_back(l[std::size_t(s)]);
  }
  std::vector<int32_t> largest(std::size_t(classes), -1);
  for (std::size_t c = 0; c < size.size(); ++c)
    if (largest[label[c]] < 0 || size[c] > size[std::size_t(largest[label[c]])]) largest[label[c]] = int32_t(c);
  std::vector<std::vector<int>> faces(size.size(), std::vector<int>(std::size_t(classes), 0));
  for (int64_t i = 0; i < n; ++i)
    if (inside[std::size_t(i)])
      neighbours(i, [&](int64_t j) {
        if (inside[std::size_t(j)] && l[std::size_t(j)] != l[std::size_t(i)]) ++faces[std::size_t(comp[std::size_t(i)])][l[std::size_t(j)]];
      });
  for (int64_t i = 0; i < n; ++i) {
    if (!inside[std::size_t(i)]) continue;
    const auto c = std::size_t(comp[std::size_t(i)]);
    if (size[c] >= min_voxels || largest[label[c]] == int32_t(c)) continue;
    int best = -1, best_faces = 0;
    for (int k = 0; k < classes; ++k)
      if (faces[c][std::size_t(k)] > best_faces) best = k, best_faces = faces[c][std::size_t(k)];
    if (best >= 0) l[std::size_t(i)] = uint8_t(best);
  }
  return l;
}

}  // namespace

TEST_CASE("one merge pass on random blobs equals the rule applied to components found by depth-first search", "[segment][merge]") {
  Grid g = Grid::axis_aligned({17, 11, 13}, {1, 1, 1});
  const auto n = static_cast<std::size_t>(g.voxel_count());
  uint32_t state = 7;
  auto next = [&] { return state = state * 1664525u + 1013904223u, state >> 8; };
  for (int round = 0; round < 4; ++round) {
    std::vector<uint8_t> l(n), inside(n);
    // Blobs: a coarse random field of 3 labels with noise, so that components of every size appear, and
    // a few holes in the region; one label rare, so that all its components are small.
    for (std::size_t i = 0; i < n; ++i) {
      const int64_t x = int64_t(i) % 17, y = int64_t(i) / 17 % 11, z = int64_t(i) / (17 * 11);
      uint8_t v = uint8_t(((x / 4) + (y / 3) * 2 + (z / 5)) % 3);
      if (next() % 6 == 0) v = uint8_t(next() % 3);
      if (next() % 97 == 0) v = 3;
      l[i] = v;
      inside[i] = next() % 13 != 0;
    }
    const std::vector<uint8_t> expected = merge_once_by_search(g, l, inside, 4, 5);
    const segment::MergeSegmentsReport r = segment::merge_small_segments(g, l, inside, 4, 5, 1);
    INFO("round " << round);
    CHECK(r.merged_segments > 10);
    CHECK(r.components > 100);
    CHECK(l == expected);
  }
}
