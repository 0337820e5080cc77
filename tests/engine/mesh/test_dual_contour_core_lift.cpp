// How both dual-contouring meshers core an ambiguous cell (engine/mesh/dual_contour_ambiguity.h, internal):
// choose_core lifts whole components only, never a core corner, and the fewest corners that make the cell
// coneable -- checked against every closed corner set on every binary and three-label 2x2x2
// configuration and on sampled four- and five-label ones. Both meshers' invariants and shared interfaces
// on those cells are checked in test_dual_contour_tet*.cpp.
#include "../../../engine/mesh/dual_contour_ambiguity.h"

#include <catch2/catch.hpp>
#include <random>
#include <string>

using namespace hewmesh::mesh::detail;

namespace {

// Whether corner set s never separates two corners that a triangle or a bridge wedge ties together:
// same-label corners along a cell edge, and the two ends of a bridged diagonal.
bool closed(const std::array<uint32_t, 8>& l, const CellDiagonals& dg, uint32_t s) {
  for (int b = 0; b < 8; ++b)
    for (int a = 0; a < 3; ++a) {
      const int o = b ^ (1 << a);
      if (l[static_cast<std::size_t>(b)] == l[static_cast<std::size_t>(o)] && ((s >> b) & 1) != ((s >> o) & 1)) return false;
    }
  for (int k = 0; k < dg.n; ++k)
    if (((s >> dg.d[static_cast<std::size_t>(k)].a) & 1) != ((s >> dg.d[static_cast<std::size_t>(k)].b) & 1)) return false;
  return true;
}

void check_lift(const std::array<uint32_t, 8>& l, bool bg_meshed) {
  if (!needs_core(l)) return;
  auto meshed = [&](uint32_t x) { return x != 0 || bg_meshed; };
  const CoreLift c = choose_core(l, meshed);
  const CellDiagonals dg = cell_diagonals(l);
  std::string name;
  for (auto v : l) name += std::to_string(v);
  INFO(name << " background meshed " << bg_meshed << ": core " << c.core << ", lift " << c.lift);
  bool any = false;
  for (uint32_t x : l) any = any || meshed(x);
  CHECK((!any || meshed(c.core)));
  REQUIRE(c.lift != 0);
  for (int b = 0; b < 8; ++b)
    if (c.lifted(b)) CHECK(l[static_cast<std::size_t>(b)] != c.core);
  CHECK(closed(l, dg, c.lift));
  CHECK(coneable(l, dg, c.lift, c.core));
  // No closed set of fewer corners, for any meshed core, would do.
  const int n = __builtin_popcount(c.lift);
  for (int b = 0; b < 8; ++b) {
    const uint32_t core = l[static_cast<std::size_t>(b)];
    if (any && !meshed(core)) continue;
    for (uint32_t s = 1; s < 256; ++s) {
      if (__builtin_popcount(s) >= n) continue;
      bool has_core = false;
      for (int k = 0; k < 8; ++k) has_core = has_core || (((s >> k) & 1) && l[static_cast<std::size_t>(k)] == core);
      if (has_core || !closed(l, dg, s)) continue;
      INFO("core " << core << " with lift " << s);
      CHECK_FALSE(coneable(l, dg, s, core));
    }
  }
}

}  // namespace

TEST_CASE("cored cells lift the fewest whole components that make them coneable", "[dual_contour][core_lift]") {
  std::array<uint32_t, 8> l{};
  for (int bits = 0; bits < 256; ++bits) {
    for (int b = 0; b < 8; ++b) l[static_cast<std::size_t>(b)] = (bits >> b) & 1;
    check_lift(l, false);
    check_lift(l, true);
  }
  for (int code = 0; code < 6561; ++code) {
    int k = code;
    for (int b = 0; b < 8; ++b) l[static_cast<std::size_t>(b)] = static_cast<uint32_t>(k % 3), k /= 3;
    check_lift(l, code % 2 == 0);
  }
  std::mt19937 rng(17);
  for (int i = 0; i < 4000; ++i) {
    const uint32_t labels = 4 + static_cast<uint32_t>(i % 2);
    for (auto& v : l) v = rng() % labels;
    check_lift(l, i % 3 == 0);
  }
}

TEST_CASE("a body-diagonal pair lifts one corner, a face checkerboard none", "[dual_contour][core_lift]") {
  // Material 1 at corners 0 and 7 only: it touches itself at the centre; lifting one of them suffices.
  const std::array<uint32_t, 8> diag{1, 2, 2, 2, 2, 2, 2, 1};
  REQUIRE(needs_core(diag));
  const CoreLift c = choose_core(diag, [](uint32_t x) { return x != 0; });
  CHECK(c.core == 2);
  CHECK(c.lift == 1u);  // the lower corner of the pair
  // A checkerboard face is resolved by its bridge alone.
  CHECK_FALSE(needs_core({1, 2, 2, 1, 1, 1, 1, 1}));
}
