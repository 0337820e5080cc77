#include "padded_labels.h"

#include <hewmesh/error.h>
#include <hewmesh/mesh/dual_contour_hex.h>
#include <hewmesh/core/hex_quality.h>
#include <hewmesh/core/material_volumes.h>
#include <hewmesh/core/stopwatch.h>

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <string>

namespace hewmesh::mesh {
namespace {

using detail::kOutside;
using detail::PaddedLabels;

constexpr uint8_t kMaxChanges = 4;  // relabellings per voxel during repair
constexpr int64_t kNoCandidate = -2;  // Mesher::relabel_one: no voxel of the cell may change

// Corners of the six faces of a cell in cyclic order.
constexpr std::array<std::array<int, 4>, 6> kCellFaces = [] {
  std::array<std::array<int, 4>, 6> f{};
  for (int n = 0; n < 3; ++n)
    for (int s = 0; s < 2; ++s) {
      const int u = 1 << ((n + 1) % 3), v = 1 << ((n + 2) % 3), o = s << n;
      f[static_cast<std::size_t>(2 * n + s)] = {o, o | u, o | u | v, o | v};
    }
  return f;
}();

// Connected components of a set of cell corners under face adjacency (corners differing in one bit);
// returns their count and writes each component's mask.
int components(uint32_t set, std::array<uint32_t, 8>& comp) {
  int n = 0;
  uint32_t left = set & 0xFFu;
  while (left) {
    uint32_t front = left & (~left + 1), seen = 0;
    while (front) {
      seen |= front;
      uint32_t next = 0;
      for (int b = 0; b < 8; ++b)
        if (front & (1u << b)) next |= (1u << (b ^ 1)) | (1u << (b ^ 2)) | (1u << (b ^ 4));
      front = next & left & ~seen;
    }
    comp[static_cast<std::size_t>(n++)] = seen;
    left &= ~seen;
  }
  return n;
}

// A non-manifold (or twisted) configuration of one material in one cell, with the corners that would
// resolve it by taking the material (add) or by giving it up (remove).
struct Problem {
  bool found = false;
  uint32_t material = 0;
  uint32_t add = 0, remove = 0;  // corner masks
};

class Mesher {
 public:
  Mesher(const LabelVolume& in, const DualContourHexParams& prm) : prm_(prm), L_(in) {}

  void repair(DualContourHexReport& rep) {
    std::vector<int64_t> work, next;
    std::vector<uint8_t> queued(static_cast<std::size_t>(L_.size()), 0);
    frozen_.assign(static_cast<std::size_t>(L_.size()), 0);
    for (int64_t c = 0; c < L_.size(); ++c)
      if (L_.is_cell(c)) work.push_back(c);
    for (int sweep = 0; !work.empty(); ++sweep) {
      next.clear();
      for (int64_t c : work) queued[static_cast<std::size_t>(c)] = 0;
      for (int64_t c : work) {
        const Problem pr = find_problem(c);
        if (!pr.found) continue;
        if (!prm_.repair || sweep >= prm_.max_repair_sweeps) report_problem(c, pr);
        if (resolve(c, pr) < 0) report_problem(c, pr);
        rep.repaired_voxels++;
        rep.forbidden_fallbacks = fallbacks_;
        // Re-examine every cell that shares a voxel with this one (a filled cell changed all eight).
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const int64_t c2 = c + dx + L_.stride[1] * dy + L_.stride[2] * dz;
              if (c2 >= 0 && c2 < L_.size() && L_.is_cell(c2) && !queued[static_cast<std::size_t>(c2)]) {
                queued[static_cast<std::size_t>(c2)] = 1;
                next.push_back(c2);
              }
            }
      }
      std::swap(work, next);
    }
  }

  // Makes the repair volume-neutral: while some label has more voxels than the input gave it and a
  // face neighbour's label fewer, such a voxel takes that neighbour's label (those with most neighbours
  // of it first, so that pits fill and bumps go), unless a cell around it would then be non-manifold or
  // twisted. Every cell is clean after repair and each change re-examines the eight cells it touches,
  // so the result is as clean; each change lowers Σ_l |count_l − input count_l| by 2.
  int64_t rebalance(const std::vector<int64_t>& want) {
    std::vector<int64_t> have(want.size(), 0);
    for (uint32_t l : L_.lab)
      if (l != kOutside) have[l]++;
    auto surplus = [&](uint32_t l) { return l != kOutside && have[l] > want[l]; };
    auto deficit = [&](uint32_t l) { return l != kOutside && have[l] < want[l]; };
    int64_t n = 0;
    std::array<std::vector<std::pair<int64_t, uint32_t>>, 7> by_support;
    for (int pass = 0; pass < 16; ++pass) {
      for (auto& b : by_support) b.clear();
      for (int64_t p = 0; p < L_.size(); ++p) {
        if (!surplus(L_[p])) continue;
        uint32_t best = kOutside;
        int best_s = 0;
        for (int a = 0; a < 6; ++a) {
          const uint32_t l = L_[p + (a & 1 ? 1 : -1) * L_.stride[static_cast<std::size_t>(a / 2)]];
          if (l == L_[p] || !deficit(l)) continue;
          const int s = support(p, l);
          if (s > best_s || (s == best_s && l < best)) best = l, best_s = s;
        }
        if (best_s > 0) by_support[static_cast<std::size_t>(best_s)].emplace_back(p, best);
      }
      int64_t changed = 0;
      for (int s = 6; s >= 1; --s)
        for (const auto& [p, to] : by_support[static_cast<std::size_t>(s)]) {
          const uint32_t from = L_[p];
          if (!surplus(from) || !deficit(to) || !may_take(p, to)) continue;
          L_.lab[static_cast<std::size_t>(p)] = to;
          if (!clean_around(p)) {
            L_.lab[static_cast<std::size_t>(p)] = from;
            continue;
          }
          have[from]--, have[to]++, changed++;
        }
      n += changed;
      if (changed == 0) break;
    }
    return n;
  }

  HexMesh build(const Grid& grid, DualContourHexReport& rep, std::vector<Eigen::Vector3d>* targets) {
    std::vector<int32_t> vid(static_cast<std::size_t>(L_.size()), -1);
    std::vector<int64_t> cell_of;
    HexMesh m;
    // VTK corner k of the hex of grid point p is the cell p − offset[k].
    static constexpr std::array<int, 8> kOffset{7, 6, 4, 5, 3, 2, 0, 1};  // bits of (1,1,1) − corner
    for (int64_t z = 1; z + 1 < L_.P[2]; ++z)
      for (int64_t y = 1; y + 1 < L_.P[1]; ++y)
        for (int64_t x = 1; x + 1 < L_.P[0]; ++x) {
          const int64_t p = L_.index(x, y, z);
          if (!meshed(L_[p])) continue;
          std::array<int32_t, 8> h{};
          for (int k = 0; k < 8; ++k) {
            const int64_t c = p - L_.corner(0, kOffset[static_cast<std::size_t>(k)]);
            int32_t& s = vid[static_cast<std::size_t>(c)];
            if (s < 0) {
              HEWMESH_ASSERT(cell_of.size() < static_cast<std::size_t>(INT32_MAX), "too many vertices for 32-bit indices");
              s = static_cast<int32_t>(cell_of.size());
              cell_of.push_back(c);
            }
            h[static_cast<std::size_t>(k)] = s;
          }
          m.hexes.push_back(h);
          m.materials.push_back(static_cast<uint16_t>(L_[p]));
        }
    // Dual vertex positions: centred and moved, padded voxel units.
    std::vector<Eigen::Vector3d> centred(cell_of.size()), moved(cell_of.size());
    std::vector<uint8_t> is_moved(cell_of.size(), 0);
    for (std::size_t v = 0; v < cell_of.size(); ++v) {
      const auto q = L_.coords(cell_of[v]);
      centred[v] = Eigen::Vector3d(static_cast<double>(q[0]), static_cast<double>(q[1]), static_cast<double>(q[2])) +
                   Eigen::Vector3d::Constant(0.5);
      moved[v] = centred[v] + prm_.mass_centre_weight * (L_.mass_centre(cell_of[v]) - centred[v]);
      is_moved[v] = (moved[v] - centred[v]).squaredNorm() > 1e-24;
      rep.moved_vertices += is_moved[v];
    }
    const bool flip = grid.voxel_to_world.topLeftCorner<3, 3>().determinant() < 0;
    if (flip)
      for (auto& h : m.hexes) std::swap_ranges(h.begin(), h.begin() + 4, h.begin() + 4);
    auto world = [&](const Eigen::Vector3d& x) { return grid.to_world(x[0] - 1, x[1] - 1, x[2] - 1); };
    m.vertices.resize(cell_of.size());
    for (std::size_t v = 0; v < cell_of.size(); ++v) m.vertices[v] = world(moved[v]);
    if (targets) {
      targets->resize(cell_of.size());
      for (std::size_t v = 0; v < cell_of.size(); ++v) (*targets)[v] = world(L_.mass_centre(cell_of[v]));
    }
    if (prm_.keep_positive) rep.recentred_vertices = keep_positive(m, centred, is_moved, world);
    return m;
  }

 // The current labels without the padding, on the input's grid.
  LabelVolume labels(const Grid& g) const {
    LabelVolume out(g, 0);
    for (int64_t z = 0; z < g.dims[2]; ++z)
      for (int64_t y = 0; y < g.dims[1]; ++y)
        for (int64_t x = 0; x < g.dims[0]; ++x)
          out.data[static_cast<std::size_t>(g.index(x, y, z))] = static_cast<uint16_t>(L_[L_.index(x + 1, y + 1, z + 1)]);
    return out;
  }

 private:
  const DualContourHexParams& prm_;
  PaddedLabels L_;
  std::vector<uint8_t> frozen_;
  int64_t fallbacks_ = 0;
 public:
  int64_t filled_cells_ = 0;
 private:

  bool meshed(uint32_t l) const { return l != kOutside && (l != 0 || prm_.mesh_background); }

  // Fewer same-label face neighbours: a better voxel to relabel.
  int support(int64_t p) const {
    int n = 0;
    for (int a = 0; a < 3; ++a) n += (L_[p + L_.stride[static_cast<std::size_t>(a)]] == L_[p]) + (L_[p - L_.stride[static_cast<std::size_t>(a)]] == L_[p]);
    return n;
  }
  // Face neighbours of p with label l.
  int support(int64_t p, uint32_t l) const {
    int n = 0;
    for (int a = 0; a < 3; ++a) n += (L_[p + L_.stride[static_cast<std::size_t>(a)]] == l) + (L_[p - L_.stride[static_cast<std::size_t>(a)]] == l);
    return n;
  }
  // No cell containing grid point p has a problem.
  bool clean_around(int64_t p) const {
    for (int b = 0; b < 8; ++b) {
      const int64_t c = p - L_.corner(0, b);
      if (c >= 0 && L_.is_cell(c) && find_problem(c).found) return false;
    }
    return true;
  }
  // Labels a and b are a forbidden pair.
  bool forbidden(uint32_t a, uint32_t b) const {
    for (const core::MaterialPair& f : prm_.forbidden)
      if ((f.a == a && f.b == b) || (f.a == b && f.b == a)) return true;
    return false;
  }
  // Voxel p may take label `to` without sharing a face with a label forbidden next to it.
  bool may_take(int64_t p, uint32_t to) const {
    if (prm_.forbidden.empty()) return true;
    for (int a = 0; a < 3; ++a)
      for (int64_t q : {p + L_.stride[static_cast<std::size_t>(a)], p - L_.stride[static_cast<std::size_t>(a)]})
        if (L_[q] != kOutside && L_[q] != to && forbidden(to, L_[q])) return false;
    return true;
  }
  // The least supported corner of `candidates` that may change (inside the grid, changed < kMaxChanges
  // times) and, when `to` is a label, may take it (may_take).
  int pick(int64_t c, uint32_t candidates, uint32_t to = kOutside) const {
    int best = -1, best_s = 99;
    for (int b = 0; b < 8; ++b) {
      const int64_t p = L_.corner(c, b);
      if ((candidates & (1u << b)) && L_[p] != kOutside && frozen_[static_cast<std::size_t>(p)] < kMaxChanges &&
          (to == kOutside || may_take(p, to))) {
        const int s = support(p);
        if (s < best_s) best = b, best_s = s;
      }
    }
    return best;
  }

  // Relabels one voxel so that the problem goes away: a neighbour takes the material or, when none may
  // change, one of the material's voxels takes its most common other face-neighbour label. Each voxel
  // changes at most kMaxChanges times, so repair ends. With forbidden pairs, the choices that keep them
  // apart come first (a neighbour, a voxel of the material, a cell fill), then the unconstrained ones.
  // Returns the voxel, or -1 when nothing may change.
  int64_t resolve(int64_t c, const Problem& pr) {
    if (!prm_.forbidden.empty()) {
      if (const int64_t p = relabel_one(c, pr, true); p >= 0) return p;
      if (const int64_t p = fill_cell(c, true); p >= 0) return p;
      fallbacks_++;
    }
    const int64_t p = relabel_one(c, pr, false);
    return p == kNoCandidate ? fill_cell(c, false) : p;
  }

  // The most common face-neighbour label of voxel p other than `material` (and, when `keep`, one that p
  // may take), or kOutside when there is none.
  uint32_t neighbour_vote(int64_t p, uint32_t material, bool keep) const {
    std::array<std::pair<uint32_t, int>, 6> votes{};
    int nv = 0;
    for (int a = 0; a < 3; ++a)
      for (int64_t q : {p + L_.stride[static_cast<std::size_t>(a)], p - L_.stride[static_cast<std::size_t>(a)]}) {
        const uint32_t l = L_[q];
        if (l == material || l == kOutside || (keep && !may_take(p, l))) continue;
        int k = 0;
        while (k < nv && votes[static_cast<std::size_t>(k)].first != l) ++k;
        if (k == nv) votes[static_cast<std::size_t>(nv++)] = {l, 0};
        votes[static_cast<std::size_t>(k)].second++;
      }
    if (nv == 0) return kOutside;
    return std::max_element(votes.begin(), votes.begin() + nv, [](const auto& x, const auto& y) {
             return x.second < y.second || (x.second == y.second && x.first > y.first);
           })->first;
  }

  // One relabelling for the problem (keep: only those keeping the forbidden pairs apart). Returns the
  // voxel, kNoCandidate when no voxel may change, -1 when the material's voxel has no label to take.
  int64_t relabel_one(int64_t c, const Problem& pr, bool keep) {
    int b = pick(c, pr.add, keep ? pr.material : kOutside);
    uint32_t to = pr.material;
    if (b < 0) {
      // The material's voxels, least supported first, until one has a label it may take.
      uint32_t left = pr.remove;
      for (to = kOutside; to == kOutside;) {
        b = pick(c, left);
        if (b < 0) return kNoCandidate;
        to = neighbour_vote(L_.corner(c, b), pr.material, keep);
        left &= ~(1u << b);
        if (!keep) break;
      }
      if (to == kOutside) return -1;
    }
    const int64_t p = L_.corner(c, b);
    L_.lab[static_cast<std::size_t>(p)] = to;
    frozen_[static_cast<std::size_t>(p)]++;
    return p;
  }

  // Last resort where single relabellings went round in circles: the whole cell takes its most common
  // label (outside voxels stay; keep: only when no changed voxel then faces a label forbidden next to
  // it). Returns a voxel of the cell, or -1 when the cell is all outside (or keep refuses).
  int64_t fill_cell(int64_t c, bool keep) {
    std::array<uint32_t, 8> l;
    int best = -1, best_n = 0;
    for (int b = 0; b < 8; ++b) l[static_cast<std::size_t>(b)] = L_[L_.corner(c, b)];
    for (int b = 0; b < 8; ++b) {
      if (l[static_cast<std::size_t>(b)] == kOutside) continue;
      const int n = static_cast<int>(std::count(l.begin(), l.end(), l[static_cast<std::size_t>(b)]));
      if (n > best_n) best = b, best_n = n;
    }
    if (best < 0) return -1;
    const uint32_t to = l[static_cast<std::size_t>(best)];
    for (int b = 0; b < 8; ++b)
      if (l[static_cast<std::size_t>(b)] != kOutside) L_.lab[static_cast<std::size_t>(L_.corner(c, b))] = to;
    if (keep)
      for (int b = 0; b < 8; ++b)
        if (l[static_cast<std::size_t>(b)] != kOutside && !may_take(L_.corner(c, b), to)) {
          for (int k = 0; k < 8; ++k) L_.lab[static_cast<std::size_t>(L_.corner(c, k))] = l[static_cast<std::size_t>(k)];
          return -1;
        }
    filled_cells_++;
    return L_.corner(c, best);
  }

  // The first non-manifold configuration of a meshed material in cell c: its voxels meet across a face
  // diagonal only, or its voxels or the others' are not face-connected in the cell, or its boundary
  // quads in the cell face opposite ways along one axis (a twist: no inner copy of the centre vertex
  // could then lie inside all of its pillow hexes).
  Problem find_problem(int64_t c) const {
    std::array<uint32_t, 8> l;
    bool mixed = false;
    for (int b = 0; b < 8; ++b) {
      l[static_cast<std::size_t>(b)] = L_[L_.corner(c, b)];
      mixed = mixed || l[static_cast<std::size_t>(b)] != l[0];
    }
    if (!mixed) return {};
    for (int b = 0; b < 8; ++b) {
      const uint32_t X = l[static_cast<std::size_t>(b)];
      if (!meshed(X)) continue;
      uint32_t S = 0;
      for (int k = 0; k < 8; ++k) S |= static_cast<uint32_t>(l[static_cast<std::size_t>(k)] == X) << k;
      if (std::countr_zero(S) != b) continue;  // each material once
      const uint32_t out = ~S & 0xFFu;
      for (const auto& f : kCellFaces) {
        auto in = [&](int i) { return (S >> f[static_cast<std::size_t>(i)]) & 1u; };
        const uint32_t face = (1u << f[0]) | (1u << f[1]) | (1u << f[2]) | (1u << f[3]);
        if ((in(0) && in(2) && !in(1) && !in(3)) || (in(1) && in(3) && !in(0) && !in(2)))
          return {true, X, face & out, face & S};
      }
      std::array<uint32_t, 8> comp{};
      if (components(S, comp) > 1) {  // two opposite corners: join them through a neighbour of one
        const int z = std::countr_zero(S);
        return {true, X, out & ((1u << (z ^ 1)) | (1u << (z ^ 2)) | (1u << (z ^ 4))), S};
      }
      if (components(out, comp) > 1) return {true, X, out, 0};  // the others are two opposite corners
      if (prm_.repair_twists)
        for (int a = 0; a < 3; ++a) {
          uint32_t up = 0, down = 0;  // columns along a whose upper / lower voxel alone is X
          for (int k = 0; k < 8; ++k) {
            if (k & (1 << a)) continue;
            const uint32_t hi = 1u << (k | (1 << a)), col = (1u << k) | hi;
            if ((S & col) == hi) up |= col;
            if ((S & col) == (1u << k)) down |= col;
          }
          if (up && down) return {true, X, (up | down) & out, (up | down) & S};
        }
    }
    return {};
  }

  [[noreturn]] void report_problem(int64_t c, const Problem& pr) const {
    // Name the voxel of the material nearest the cell's lowest corner, in unpadded voxel coordinates.
    int64_t p = c;
    for (int b = 0; b < 8; ++b)
      if (L_[L_.corner(c, b)] == pr.material) {
        p = L_.corner(c, b);
        break;
      }
    const auto q = L_.coords(p);
    fail(ErrorKind::InvalidInput,
         "hex dual contouring: the boundary of material " + std::to_string(pr.material) +
             " is not a manifold at voxel (" + std::to_string(q[0] - 1) + ", " + std::to_string(q[1] - 1) + ", " +
             std::to_string(q[2] - 1) + ") (voxels of it touch only along an edge or at a corner)" +
             (prm_.repair ? " and relabelling could not resolve it" : "; enable repair to relabel such voxels"));
  }

  template <class World>
  int64_t keep_positive(HexMesh& m, const std::vector<Eigen::Vector3d>& centred, std::vector<uint8_t>& is_moved,
                        const World& world) const {
    int64_t recentred = 0;
    std::vector<std::size_t> todo;
    for (std::size_t h = 0; h < m.hexes.size(); ++h)
      for (int32_t v : m.hexes[h])
        if (is_moved[static_cast<std::size_t>(v)]) {
          todo.push_back(h);
          break;
        }
    bool changed = true;
    while (changed) {
      changed = false;
      for (std::size_t h : todo) {
        if (core::hex_scaled_jacobian(core::hex_points(m, h)) > prm_.min_scaled_jacobian) continue;
        for (int32_t v : m.hexes[h])
          if (is_moved[static_cast<std::size_t>(v)]) {
            is_moved[static_cast<std::size_t>(v)] = 0;
            m.vertices[static_cast<std::size_t>(v)] = world(centred[static_cast<std::size_t>(v)]);
            recentred++;
            changed = true;
          }
      }
    }
    return recentred;
  }
};

// Input checks shared by dual_contour_hex and repair_hex_labels; returns the voxel count of every label.
std::vector<int64_t> check_input(const LabelVolume& labels, const DualContourHexParams& params) {
  const Grid& g = labels.grid;
  if (g.dims[0] < 1 || g.dims[1] < 1 || g.dims[2] < 1 || labels.data.size() != static_cast<std::size_t>(g.voxel_count()))
    fail(ErrorKind::InvalidInput, "hex dual contouring: the label volume is empty or its data does not match its dims");
  std::vector<int64_t> count(65536, 0);
  for (uint16_t l : labels.data) count[l]++;
  int distinct = 0;
  for (int64_t c : count) distinct += c > 0;
  if (distinct == 1) {
    const uint16_t only = labels.data[0];
    fail(ErrorKind::InvalidInput,
         only == 0 ? std::string("hex dual contouring: every voxel is background (label 0); nothing to mesh")
                   : "hex dual contouring: every voxel has label " + std::to_string(only) +
                         "; expected at least two labels (a material and background or another material)");
  }
  if (!(params.mass_centre_weight >= 0 && params.mass_centre_weight <= 1) || params.max_repair_sweeps < 0 ||
      !(params.min_scaled_jacobian < 1))
    fail(ErrorKind::InvalidInput, "hex dual contouring: mass_centre_weight must be in [0, 1], max_repair_sweeps >= 0 "
                                  "and min_scaled_jacobian < 1");
  return count;
}

}  // namespace

LabelVolume repair_hex_labels(const LabelVolume& labels, const DualContourHexParams& params, DualContourHexReport* report) {
  const core::Stopwatch t0;
  const std::vector<int64_t> count = check_input(labels, params);
  DualContourHexReport rep;
  Mesher mesher(labels, params);
  mesher.repair(rep);
  if (params.keep_volumes && rep.repaired_voxels > 0) rep.rebalanced_voxels = mesher.rebalance(count);
  const double voxel_volume = std::abs(labels.grid.voxel_to_world.topLeftCorner<3, 3>().determinant());
  for (std::size_t m = 0; m < count.size(); ++m) {
    if (count[m] == 0 || (m == 0 && !params.mesh_background)) continue;
    MaterialStats st;
    st.material = static_cast<uint16_t>(m);
    st.voxels = count[m];
    st.voxel_volume = static_cast<double>(count[m]) * voxel_volume;
    rep.materials.push_back(st);
  }
  rep.seconds = t0.seconds();
  if (report) *report = std::move(rep);
  return mesher.labels(labels.grid);
}

HexMesh dual_contour_hex(const LabelVolume& labels, const DualContourHexParams& params, DualContourHexReport* report,
                         std::vector<Eigen::Vector3d>* mass_centres) {
  const core::Stopwatch t0;
  const Grid& g = labels.grid;
  const std::vector<int64_t> count = check_input(labels, params);
  DualContourHexReport rep;
  Mesher mesher(labels, params);
  mesher.repair(rep);
  if (params.keep_volumes && rep.repaired_voxels > 0) rep.rebalanced_voxels = mesher.rebalance(count);
  HexMesh mesh = mesher.build(g, rep, mass_centres);
  std::vector<MaterialStats> per(core::kMaterialSlots);
  const std::vector<double> volumes = core::hex_material_volumes(mesh);
  for (std::size_t h = 0; h < mesh.hexes.size(); ++h) per[mesh.materials[h]].elements++;
  for (std::size_t m = 0; m < per.size(); ++m) per[m].volume = volumes[m];
  const double voxel_volume = std::abs(g.voxel_to_world.topLeftCorner<3, 3>().determinant());
  for (std::size_t m = 0; m < per.size(); ++m) {
    if (count[m] == 0 || (m == 0 && !params.mesh_background)) continue;
    per[m].material = static_cast<uint16_t>(m);
    per[m].voxels = count[m];
    per[m].voxel_volume = static_cast<double>(count[m]) * voxel_volume;
    rep.materials.push_back(per[m]);
  }
  rep.vertices = static_cast<int64_t>(mesh.vertices.size());
  rep.hexes = static_cast<int64_t>(mesh.hexes.size());
  rep.seconds = t0.seconds();
  if (report) *report = std::move(rep);
  return mesh;
}

}  // namespace hewmesh::mesh
