// CPU reference reductions: exact on small hand-made inputs.
#include <catch2/catch.hpp>
#include <hewmesh/reduce/reduce.h>

#include <vector>

using namespace hewmesh;

TEST_CASE("reduce_stats of an empty array is sum 0, min +inf, max -inf", "[reduce]") {
  std::vector<float> v;
  auto r = reduce::reduce_stats(v);
  CHECK(r.count == 0);
  CHECK(r.sum == 0.0);
  CHECK(r.min > 1e38f);
  CHECK(r.max < -1e38f);
}

TEST_CASE("reduce_stats sums, mins and maxes small arrays exactly", "[reduce]") {
  std::vector<float> v = {3.5f, -2.0f, 7.25f, 0.0f, 1.0f};
  auto r = reduce::reduce_stats(v);
  CHECK(r.sum == 9.75);
  CHECK(r.min == -2.0f);
  CHECK(r.max == 7.25f);
  CHECK(r.count == 5);
}

TEST_CASE("histogram256 puts values in floor((x-lo)*256/(hi-lo)) and clamps outside values to the end bins", "[reduce]") {
  std::vector<float> v = {0.0f, 0.5f, 1.0f, 255.9f, 256.0f, -5.0f, 1000.0f};
  auto h = reduce::histogram256(v, 0.0f, 256.0f);
  CHECK(h.bins[0] == 3);  // 0, 0.5, and -5 (clamped)
  CHECK(h.bins[1] == 1);
  CHECK(h.bins[255] == 3);  // 255.9, 256 (top edge) and 1000 (clamped)
  CHECK(h.total() == v.size());
}

TEST_CASE("histogram256 with hi <= lo puts everything in bin 0", "[reduce]") {
  std::vector<float> v = {1.0f, 2.0f, 3.0f};
  auto h = reduce::histogram256(v, 5.0f, 5.0f);
  CHECK(h.bins[0] == 3);
}
