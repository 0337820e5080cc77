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
