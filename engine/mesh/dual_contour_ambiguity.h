// Internal to engine/mesh: the topology-ambiguity tests of dual contouring (dual_contour_tet.cpp), shared
// with the adaptive mesher (dual_contour_tet_adaptive.cpp) so that both resolve every ambiguous face and
// cell the same way and therefore produce the same material interfaces there.
//
// face_bridge: which diagonal of a grid face (corner labels in cyclic order) is bridged: 0 for q0-q2, 1 for
// q1-q3, -1 when the face is not ambiguous; a two-label checkerboard bridges the higher label.
// needs_core: whether a cell (corner labels, bit 0: +x, bit 1: +y, bit 2: +z) cannot be coned from its
// centre, i.e. some material's part of the cell boundary (after face bridging) or its complement is not
// connected; lifted_labels: which labels of such a cell are lifted off its centre by the core.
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

// Whether the cell can be coned from its centre once every label l of its corners and bridges reads as
// map(l): no material's part of the cell boundary (after the face bridging of the original labels), nor
// its complement, falls apart. The bridges stay where the original labels put them.
template <class Map>
inline bool coneable(const std::array<uint32_t, 8>& l, Map map) {
  struct Diag {
    int a, b;
    uint32_t label;
  };
  std::array<Diag, 6> diags{};
  int nd = 0;
  auto L = [&](int b) { return l[static_cast<std::size_t>(b)]; };
  for (int n = 0; n < 3; ++n)
    for (int s = 0; s < 2; ++s) {
      const int u = 1 << ((n + 1) % 3), v = 1 << ((n + 2) % 3), o = s << n;
      const std::array<int, 4> q{o, o | u, o | u | v, o | v};
      const int d = face_bridge({L(q[0]), L(q[1]), L(q[2]), L(q[3])});
      if (d >= 0) diags[static_cast<std::size_t>(nd++)] = {q[static_cast<std::size_t>(d)], q[static_cast<std::size_t>(d + 2)], map(L(q[static_cast<std::size_t>(d)]))};
    }
  std::array<uint32_t, 8> m;
  for (int b = 0; b < 8; ++b) m[static_cast<std::size_t>(b)] = map(L(b));
  for (int b = 0; b < 8; ++b) {
    const uint32_t mat = m[static_cast<std::size_t>(b)];
    bool first = true;
    for (int b0 = 0; b0 < b; ++b0) first = first && m[static_cast<std::size_t>(b0)] != mat;
    if (!first) continue;
    uint32_t in = 0;
    for (int k = 0; k < 8; ++k)
      if (m[static_cast<std::size_t>(k)] == mat) in |= 1u << k;
    std::array<uint8_t, 8> in_extra{}, out_extra{};
    for (int k = 0; k < nd; ++k) {
      const auto& dg = diags[static_cast<std::size_t>(k)];
      auto& e = dg.label == mat ? in_extra : out_extra;
      e[static_cast<std::size_t>(dg.a)] |= static_cast<uint8_t>(1u << dg.b);
      e[static_cast<std::size_t>(dg.b)] |= static_cast<uint8_t>(1u << dg.a);
    }
    const uint32_t out = ~in & 0xFFu;
    if (cell_components(in, in_extra) > 1 || (out && cell_components(out, out_extra) > 1)) return false;
  }
  return true;
}

inline bool needs_core(const std::array<uint32_t, 8>& l) {
  return !coneable(l, [](uint32_t x) { return x; });
}

// The labels of a cored cell whose boundary triangles are lifted off the centre (extruded to prisms with
// the core label inside): the fewest corners' labels (then the first such set, labels ascending) such
// that the cell reads as coneable when they read as the core label. The other labels' triangles are
// coned from the centre as in an uncored cell; lifting every non-core label, as both meshers once did,
// always qualifies but costs each of their triangles a prism and a core cone. Shared by both meshers so
// that they lift the same triangles and keep the same interfaces.
struct LiftedLabels {
  std::array<uint32_t, 8> label{};
  int n = 0;
  bool has(uint32_t l) const {
    for (int i = 0; i < n; ++i)
      if (label[static_cast<std::size_t>(i)] == l) return true;
    return false;
  }
};

inline LiftedLabels lifted_labels(const std::array<uint32_t, 8>& l, uint32_t core) {
  std::array<uint32_t, 8> other{};
  std::array<int, 8> corners{};
  int no = 0;
  for (int b = 0; b < 8; ++b) {
    const uint32_t x = l[static_cast<std::size_t>(b)];
    if (x == core) continue;
    int i = 0;
    while (i < no && other[static_cast<std::size_t>(i)] != x) ++i;
    if (i == no) other[static_cast<std::size_t>(no++)] = x;
    corners[static_cast<std::size_t>(i)]++;
  }
  // Labels ascending (with their corner counts), so that the choice depends on the labels alone.
  for (int i = 1; i < no; ++i)
    for (int j = i; j > 0 && other[static_cast<std::size_t>(j)] < other[static_cast<std::size_t>(j - 1)]; --j) {
      std::swap(other[static_cast<std::size_t>(j)], other[static_cast<std::size_t>(j - 1)]);
      std::swap(corners[static_cast<std::size_t>(j)], corners[static_cast<std::size_t>(j - 1)]);
    }
  const uint32_t all = (1u << no) - 1;
  uint32_t best = all;
  int best_cost = 9;
  for (uint32_t mask = 1; mask <= all; ++mask) {
    int cost = 0;
    for (int i = 0; i < no; ++i)
      if (mask >> i & 1) cost += corners[static_cast<std::size_t>(i)];
    if (cost >= best_cost) continue;
    const bool ok = coneable(l, [&](uint32_t x) {
      for (int i = 0; i < no; ++i)
        if ((mask >> i & 1) && other[static_cast<std::size_t>(i)] == x) return core;
      return x;
    });
    if (ok) best = mask, best_cost = cost;
  }
  LiftedLabels r;
  for (int i = 0; i < no; ++i)
    if (best >> i & 1) r.label[static_cast<std::size_t>(r.n++)] = other[static_cast<std::size_t>(i)];
  return r;
}

// The input checks every dual-contouring mesher makes (empty grid, a constant volume, bad parameters),
// as one-line InvalidInput errors; returns the voxel count of each label 0..max.
std::vector<int64_t> check_dual_contour_input(const LabelVolume& labels, const DualContourTetParams& params);

// Fills report->materials (per meshed material: voxels, elements, mesh volume, voxel volume), vertices and tets.
void fill_material_stats(const TetMesh& mesh, const Grid& grid, const std::vector<int64_t>& count,
                         const DualContourTetParams& params, DualContourTetReport& rep);

}  // namespace hewmesh::mesh::detail
