// ω-ring neighbourhoods and their incrementally maintained label counts.
#include <catch2/catch.hpp>
#include <hewmesh/error.h>
#include <hewmesh/segment/ring_counts.h>

#include <random>

using namespace hewmesh;

TEST_CASE("the omega-ring has 6, 32, 122 and 4168 neighbours for omega 1, 2, 3 and 10", "[segment][ring]") {
  CHECK(segment::ring_offsets(1).size() == 6);
  CHECK(segment::ring_offsets(2).size() == 32);
  CHECK(segment::ring_offsets(3).size() == 122);
  CHECK(segment::ring_offsets(10).size() == 4168);
  for (const auto& d : segment::ring_offsets(3)) CHECK(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= 9);
  CHECK_THROWS_AS(segment::ring_offsets(0), Error);
  CHECK_THROWS_AS(segment::ring_offsets(11), Error);
}

TEST_CASE("ring counts updated from changed voxels equal a full recount, with a mask and 2 threads", "[segment][ring]") {
  Grid g = Grid::axis_aligned({23, 17, 19}, {1, 1, 1});
  const auto n = static_cast<std::size_t>(g.voxel_count());
  std::mt19937 rng(5);
  std::vector<uint8_t> inside(n), labels(n), next(n);
  for (std::size_t i = 0; i < n; ++i) {
    inside[i] = rng() % 7 != 0;
    labels[i] = static_cast<uint8_t>(rng() % 3);
  }
  for (int omega : {1, 3}) {
    segment::RingCounts inc(g, inside, 3, omega, 2), full(g, inside, 3, omega, 1);
    inc.recount(labels);
    std::vector<uint8_t> cur = labels;
    for (int round = 0; round < 3; ++round) {
      std::vector<int64_t> changed;
      next = cur;
      for (std::size_t i = 0; i < n; ++i)
        if (inside[i] && rng() % 5 == 0) {
          next[i] = static_cast<uint8_t>(rng() % 3);
          if (next[i] != cur[i]) changed.push_back(static_cast<int64_t>(i));
        }
      inc.apply_changes(changed, cur, next);
      cur = next;
    }
    full.recount(cur);
    INFO("omega " << omega);
    CHECK(inc.counts() == full.counts());
    CHECK(inc.valid_counts() == full.valid_counts());
    // Spot check one interior voxel against a direct count.
    const int64_t i = g.index(11, 8, 9);
    uint32_t direct[3] = {0, 0, 0};
    for (const auto& d : segment::ring_offsets(omega)) {
      const int64_t j = g.index(11 + d[0], 8 + d[1], 9 + d[2]);
      if (inside[static_cast<std::size_t>(j)]) ++direct[cur[static_cast<std::size_t>(j)]];
    }
    if (inside[static_cast<std::size_t>(i)])
      for (int k = 0; k < 3; ++k) CHECK(full.count(i, k) == direct[k]);
  }
}

TEST_CASE("ring counts found by comparing labels or from marked labels equal those from a changed list, for packed, uint8 and uint16 counters", "[segment][ring]") {
  Grid g = Grid::axis_aligned({19, 13, 21}, {1, 1, 1});
  const auto n = static_cast<std::size_t>(g.voxel_count());
  std::mt19937 rng(11);
  std::vector<uint8_t> inside(n), labels(n), next(n);
  for (std::size_t i = 0; i < n; ++i) {
    inside[i] = rng() % 5 != 0;
    labels[i] = inside[i] ? static_cast<uint8_t>(rng() % 4) : 0;
  }
  for (int omega : {1, 3, 4}) {
    segment::RingCounts listed(g, inside, 4, omega, 2), compared(g, inside, 4, omega, 2), full(g, inside, 4, omega, 1),
        marked(g, inside, 4, omega, 3);
    CHECK(listed.packed() == (omega == 1));  // 4 classes × 3 bits fit a uint16 word; 4 × 7 bits do not
    CHECK(listed.wide() == (omega == 4));    // 6 and 122 neighbours fit uint8, 256 do not
    listed.recount(labels);
    compared.recount(labels);
    marked.recount(labels);
    std::vector<uint8_t> cur = labels;
    for (int round = 0; round < 3; ++round) {
      std::vector<int64_t> changed;
      next = cur;
      for (std::size_t i = 0; i < n; ++i)
        if (inside[i] && rng() % 3 == 0) {
          next[i] = static_cast<uint8_t>(rng() % 4);
          if (next[i] != cur[i]) changed.push_back(static_cast<int64_t>(i));
        }
      listed.apply_changes(changed, cur, next);
      compared.apply_changes(cur, next);
      // The same change as cvt_assign_marked leaves it: the new label, the old one + 1 in the high nibble.
      std::vector<uint8_t> marks = cur;
      for (std::size_t i = 0; i < n; ++i)
        if (next[i] != cur[i]) marks[i] = static_cast<uint8_t>(next[i] | ((cur[i] + 1) << 4));
      marked.apply_marked_changes(marks);
      CHECK(marks == next);  // the marks are cleared
      cur = next;
    }
    full.recount(cur);
    INFO("omega " << omega);
    CHECK(compared.counts() == listed.counts());
    CHECK(compared.counts() == full.counts());
    CHECK(marked.counts() == full.counts());
    // The valid count is the number of in-region ring neighbours, whatever their labels.
    const int64_t i = g.index(9, 6, 10);
    uint32_t m = 0;
    for (const auto& d : segment::ring_offsets(omega)) m += inside[static_cast<std::size_t>(g.index(9 + d[0], 6 + d[1], 10 + d[2]))];
    CHECK(full.valid(i) == (inside[static_cast<std::size_t>(i)] ? m : 0u));
  }
}
