// Internal to engine/mesh: the topology-ambiguity tests of dual contouring (dual_contour_tet.cpp), shared
// with the adaptive mesher (dual_contour_tet_adaptive.cpp) so that both resolve every ambiguous face and
// cell the same way and therefore produce the same material interfaces there.
//
// face_bridge: which diagonal of a grid face (corner labels in cyclic order) is bridged: 0 for q0-q2, 1 for
// q1-q3, -1 when the face is not ambiguous; a two-label checkerboard bridges the higher label.
// needs_core: whether a cell (corner labels, bit 0: +x, bit 1: +y, bit 2: +z) cannot be coned from its
// centre, i.e. some material's part of the cell boundary (after face bridging) or its complement is not
// connected; choose_core: how such a cell's core is made.
#pragma once
#include <hewmesh/mesh/dual_contour_tet.h>
#include <hewmesh/tet_mesh.h>
#include <hewmesh/volume.h>

#include <array>
#include <cstdint>

namespace hewmesh::mesh::detail {

inline int face_bridge(const std::array<uint32_t, 4>& l) {
  const bool a02 = l[0] == l[2] && l[1] != l[0] && l[3] != l[0];
  const bool a13 = l[1] == l[3] && l[0] != l[1] && l[2] != l[1];
  if (a02 && a13) return l[0] > l[1] ? 0 : 1;
  if (a02) return 0;
  if (a13) return 1;
  return -1;
}

// Connected components of the corner set `set` (bits) of a cell through its 12 edges plus the extra
// adjacencies `extra` (bridged face diagonals).
inline int cell_components(uint32_t set, const std::array<uint8_t, 8>& extra) {
  int n = 0;
  uint32_t left = set;
  while (left) {
    uint32_t front = left & (~left + 1), seen = 0;
    while (front) {
      seen |= front;
      uint32_t next = 0;
      for (int b = 0; b < 8; ++b)
        if (front & (1u << b)) next |= (1u << (b ^ 1)) | (1u << (b ^ 2)) | (1u << (b ^ 4)) | extra[static_cast<std::size_t>(b)];
      front = next & set & ~seen;
    }
    left &= ~seen;
    ++n;
  }
  return n;
}

// The bridged face diagonals of a cell: corners a, b (bit 0: +x, bit 1: +y, bit 2: +z) joined through the
// face by their label's wedge.
struct CellDiagonals {
  struct Diag {
    int a, b;
    uint32_t label;
  };
  std::array<Diag, 6> d{};
  int n = 0;
};

inline CellDiagonals cell_diagonals(const std::array<uint32_t, 8>& l) {
  CellDiagonals r;
  auto L = [&](int b) { return l[static_cast<std::size_t>(b)]; };
  for (int n = 0; n < 3; ++n)
    for (int s = 0; s < 2; ++s) {
      const int u = 1 << ((n + 1) % 3), v = 1 << ((n + 2) % 3), o = s << n;
      const std::array<int, 4> q{o, o | u, o | u | v, o | v};
      const int d = face_bridge({L(q[0]), L(q[1]), L(q[2]), L(q[3])});
      if (d >= 0) r.d[static_cast<std::size_t>(r.n++)] = {q[static_cast<std::size_t>(d)], q[static_cast<std::size_t>(d + 2)], L(q[static_cast<std::size_t>(d)])};
    }
  return r;
}

// Whether the cell can be coned from its centre once the corners in `lift` (bits) read as label `core`,
// and so do the bridges between them: no material's part of the cell boundary (after the face bridging
// of the original labels), nor its complement, falls apart. With lift = 0 this is the uncored test.
inline bool coneable(const std::array<uint32_t, 8>& l, const CellDiagonals& dg, uint32_t lift, uint32_t core) {
  std::array<uint32_t, 8> m;
  for (int b = 0; b < 8; ++b) m[static_cast<std::size_t>(b)] = (lift >> b & 1) ? core : l[static_cast<std::size_t>(b)];
  for (int b = 0; b < 8; ++b) {
    const uint32_t mat = m[static_cast<std::size_t>(b)];
    bool first = true;
    for (int b0 = 0; b0 < b; ++b0) first = first && m[static_cast<std::size_t>(b0)] != mat;
    if (!first) continue;
    uint32_t in = 0;
    for (int k = 0; k < 8; ++k)
      if (m[static_cast<std::size_t>(k)] == mat) in |= 1u << k;
    std::array<uint8_t, 8> in_extra{}, out_extra{};
    for (int k = 0; k < dg.n; ++k) {
      const auto& g = dg.d[static_cast<std::size_t>(k)];
      const uint32_t gl = (lift >> g.a & 1) ? core : g.label;
      auto& e = gl == mat ? in_extra : out_extra;
      e[static_cast<std::size_t>(g.a)] |= static_cast<uint8_t>(1u << g.b);
      e[static_cast<std::size_t>(g.b)] |= static_cast<uint8_t>(1u << g.a);
    }
    const uint32_t out = ~in & 0xFFu;
    if (cell_components(in, in_extra) > 1 || (out && cell_components(out, out_extra) > 1)) return false;
  }
  return true;
}

inline bool needs_core(const std::array<uint32_t, 8>& l) { return !coneable(l, cell_diagonals(l), 0, 0); }

// The cell corner (bits) of corner k (cyclic order p, p + u, p + u + v, p + v; u = n + 1, v = n + 2 mod 3)
// of the cell's face normal to axis n on side s (0: lower, 1: upper).
inline int face_corner_in_cell(int n, int s, int k) {
  const int u = (n + 1) % 3, v = (n + 2) % 3;
  return (s << n) | ((k == 1 || k == 2) << u) | ((k >= 2) << v);
}

// How a cored cell is meshed: its core label, and the corners whose boundary triangles are lifted off the
// centre (extruded to prisms around the core); every other triangle is coned from the centre as in an
// uncored cell. A corner's triangles are those in its octant of the cell boundary, except a bridge
// wedge's, which go with the corners it joins. Lifting is by component (corners of one label joined by
// cell edges or their bridges), so that no triangle straddles a lifted and an unlifted corner, and the
// fewest corners are lifted that make the cell coneable once they read as the core label (lifting every
// non-core corner, as both meshers once did, always qualifies). Among the meshed labels (all labels if
// none is meshed, so that no volume is lost to the background), the core is the one that lifts fewest
// corners, then the most frequent, then the lower label; ties between lifts go to the lowest corner
// bits. Shared by both meshers so that they lift the same triangles and keep the same interfaces.
struct CoreLift {
  uint32_t core = 0;
  uint32_t lift = 0;  // corner bits
  bool lifted(int corner) const { return (lift >> corner & 1) != 0; }
};

template <class Meshed>
inline CoreLift choose_core(const std::array<uint32_t, 8>& l, Meshed meshed) {
  const CellDiagonals dg = cell_diagonals(l);
  // Components of each label's corners: joined by cell edges and by that label's bridges.
  std::array<uint8_t, 8> extra{};
  for (int k = 0; k < dg.n; ++k) {
    const auto& g = dg.d[static_cast<std::size_t>(k)];
    extra[static_cast<std::size_t>(g.a)] |= static_cast<uint8_t>(1u << g.b);
    extra[static_cast<std::size_t>(g.b)] |= static_cast<uint8_t>(1u << g.a);
  }
  std::array<uint32_t, 8> comp{};  // corner bits of each component, in order of their lowest corner
  int nc = 0;
  uint32_t done = 0;
  for (int b = 0; b < 8; ++b) {
    if (done >> b & 1) continue;
    uint32_t same = 0;
    for (int k = 0; k < 8; ++k)
      if (l[static_cast<std::size_t>(k)] == l[static_cast<std::size_t>(b)]) same |= 1u << k;
    uint32_t seen = 1u << b, front = seen;
    while (front) {
      uint32_t next = 0;
      for (int k = 0; k < 8; ++k)
        if (front >> k & 1) next |= (1u << (k ^ 1)) | (1u << (k ^ 2)) | (1u << (k ^ 4)) | extra[static_cast<std::size_t>(k)];
      front = next & same & ~seen;
      seen |= front;
    }
    comp[static_cast<std::size_t>(nc++)] = seen;
    done |= seen;
  }
  bool any = false;
  for (uint32_t x : l) any = any || meshed(x);
  CoreLift best;
  int best_cost = 99, best_count = -1;
  for (int b = 0; b < 8; ++b) {
    const uint32_t cand = l[static_cast<std::size_t>(b)];
    if (any && !meshed(cand)) continue;
    bool seen = false;
    for (int b0 = 0; b0 < b; ++b0) seen = seen || l[static_cast<std::size_t>(b0)] == cand;
    if (seen) continue;
    int count = 0;
    for (uint32_t x : l) count += x == cand;
    // The other labels' components; every union of them, fewest corners first, then lowest bits.
    std::array<uint32_t, 8> units{};
    int nu = 0;
    for (int c = 0; c < nc; ++c)
      if (l[static_cast<std::size_t>(__builtin_ctz(comp[static_cast<std::size_t>(c)]))] != cand) units[static_cast<std::size_t>(nu++)] = comp[static_cast<std::size_t>(c)];
    uint32_t lift = 0;
    int cost = 99;
    for (uint32_t mask = 1; mask < (1u << nu); ++mask) {
      uint32_t bits = 0;
      for (int i = 0; i < nu; ++i)
        if (mask >> i & 1) bits |= units[static_cast<std::size_t>(i)];
      const int c = __builtin_popcount(bits);
      if (c > cost || (c == cost && bits >= lift) || c > best_cost) continue;
      if (coneable(l, dg, bits, cand)) lift = bits, cost = c;
    }
    if (cost < best_cost || (cost == best_cost && (count > best_count || (count == best_count && cand < best.core)))) {
      best.core = cand, best.lift = lift;
      best_cost = cost, best_count = count;
    }
  }
  return best;
}

// The input checks every dual-contouring mesher makes (empty grid, a constant volume, bad parameters),
// as one-line InvalidInput errors; returns the voxel count of each label 0..max.
std::vector<int64_t> check_dual_contour_input(const LabelVolume& labels, const DualContourTetParams& params);

// Fills report->materials (per meshed material: voxels, elements, mesh volume, voxel volume), vertices and tets.
void fill_material_stats(const TetMesh& mesh, const Grid& grid, const std::vector<int64_t>& count,
                         const DualContourTetParams& params, DualContourTetReport& rep);

}  // namespace hewmesh::mesh::detail
