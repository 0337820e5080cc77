#include <hewmesh/error.h>
#include <hewmesh/mesh/dual_contour_tet_adaptive.h>
#include <hewmesh/core/tet_quality.h>
#include <hewmesh/core/progress_meter.h>
#include <hewmesh/core/stopwatch.h>

#include <Eigen/LU>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <unordered_map>

#include "dual_contour_ambiguity.h"
#include "padded_labels.h"
#include "voxel_octree.h"

namespace hewmesh::mesh {
namespace {

using detail::kOutside;
using Vec3i = std::array<int64_t, 3>;

constexpr uint32_t kUnmeshed = detail::kUnmeshedClass;  // octree class of background (unless meshed) and outside voxels
constexpr uint32_t kMixed = detail::kMixedClass;        // octree class of a block with several classes (or a DC voxel)

// A vertex before it has an index: >= 0 a point of the doubled lattice (voxel corners even in all three
// coordinates, voxel centres odd in all, voxel face centres odd in two, voxel edge midpoints odd in one),
// < 0 a bridge point g of the uniform mesher, -(1 + (4 * (3 * p + n) + slot)).
using Ref = int64_t;

class Adaptive {
 public:
  // caps: per material label, its level cap (tissue sizes; empty: max_level for all).
  Adaptive(const LabelVolume& in, const AdaptiveTetParams& prm, std::vector<int8_t> caps)
      : prm_(prm), L_(in), caps_(std::move(caps)) {
    for (int a = 0; a < 3; ++a) {
      P_[static_cast<std::size_t>(a)] = L_.P[static_cast<std::size_t>(a)];
      X_[static_cast<std::size_t>(a)] = 2 * P_[static_cast<std::size_t>(a)] + 1;
    }
    vid_.assign(static_cast<std::size_t>(X_[0] * X_[1] * X_[2]), -1);
  }

  // Steps 1-5; cancellation checked between them and between the leaves of each z-slab of a level.
  void run(DualContourTetReport& rep, core::ProgressMeter& meter) {
    find_ambiguities(dc_, rep);
    meter.check_cancelled();
    oct_.emplace(P_, voxel_classes(), prm_.max_level, caps_);
    meter.check_cancelled();
    meter.report(0.2, "octree");
    for (int64_t v = 0; v < L_.size(); ++v)
      if (dc_[static_cast<std::size_t>(v)]) {
        emit_dc_voxel(L_.coords(v));
        rep.dc_voxels++;
      }
    n_dc_ = static_cast<int32_t>(pos_.size());
    rep.dc_tets = static_cast<int64_t>(tets_.size());
    rep.cored_tets = cored_tets_;
    rep.lifted_corners = lifted_corners_;
    meter.report(0.4, "leaves");
    emit_leaves(rep, meter);
  }

  // Step 5 over the octree's leaves, level by level.
  void emit_leaves(DualContourTetReport& rep, core::ProgressMeter& meter) {
    const int K = oct_->top();
    rep.cells_per_level.assign(static_cast<std::size_t>(K + 1), 0);
    rep.tets_per_level.assign(static_cast<std::size_t>(K + 1), 0);
    for (int k = 0; k <= K; ++k) {
      const auto& d = oct_->dims(k);
      for (int64_t z = 0; z < d[2]; ++z) {
        meter.check_cancelled();
        for (int64_t y = 0; y < d[1]; ++y)
          for (int64_t x = 0; x < d[0]; ++x) {
            const Vec3i b{x, y, z};
            if (!oct_->leaf(k, b)) continue;
            const uint32_t c = oct_->leaf_class(k, b);
            if (c == kMixed || c == kUnmeshed) continue;  // DC voxel (done) or nothing to mesh
            const std::size_t before = tets_.size();
            emit_leaf(k, b, c, rep);
            coarsest_[c] = static_cast<int8_t>(k);  // levels ascend
            rep.cells_per_level[static_cast<std::size_t>(k)]++;
            rep.tets_per_level[static_cast<std::size_t>(k)] += static_cast<int64_t>(tets_.size() - before);
          }
      }
    }
  }

  // The coarsest leaf level of each material's leaves (-1: none).
  const std::vector<int8_t>& coarsest() const { return coarsest_; }

  TetMesh finish(const Grid& grid) {
    TetMesh m;
    const Eigen::Matrix3d A = grid.voxel_to_world.topLeftCorner<3, 3>();
    const Eigen::Vector3d o = grid.to_world(-1, -1, -1);  // padded index 0
    m.vertices.resize(pos_.size());
    for (std::size_t i = 0; i < pos_.size(); ++i) m.vertices[i] = A * pos_[i] + o;
    if (A.determinant() < 0)
      for (auto& t : tets_) std::swap(t[2], t[3]);
    m.tets = std::move(tets_);
    m.materials = std::move(mats_);
    return m;
  }

 private:
  const AdaptiveTetParams& prm_;
  detail::PaddedLabels L_;
  std::vector<int8_t> caps_;                          // per material label: its level cap (or empty)
  std::vector<int8_t> coarsest_ = std::vector<int8_t>(65536, -1);  // per material label: its coarsest leaf level
  Vec3i P_{}, X_{};
  std::optional<detail::VoxelOctree> oct_;  // over the padded grid's voxels (step 2)
  std::vector<uint8_t> dc_;         // per voxel: meshed as the uniform mesher
  std::vector<uint8_t> cored_;      // per cell (lowest padded grid point): cored by the uniform mesher
  std::vector<int32_t> vid_;        // per doubled lattice point: vertex index
  std::unordered_map<int64_t, int32_t> gid_;  // bridge points
  struct PairHash {
    std::size_t operator()(const std::pair<int64_t, int64_t>& p) const {
      return std::hash<int64_t>()(p.first * 0x9E3779B97F4A7C15LL ^ p.second);
    }
  };
  std::unordered_map<std::pair<int64_t, int64_t>, int32_t, PairHash> inner_;  // (cored cell, ref) -> inner copy
  std::unordered_map<int64_t, std::vector<Ref>> split_;  // cored cell -> its split vertices (sorted)
  std::unordered_map<int64_t, detail::CoreLift> lift_;    // cored cell -> its core and lifted corners
  std::unordered_map<int64_t, bool> quiet_;               // 6 * cored cell + face -> quiet_face
  int64_t cored_tets_ = 0, lifted_corners_ = 0;
  int32_t n_dc_ = 0;  // vertices made by the DC voxels come first
  std::vector<Eigen::Vector3d> pos_;  // padded voxel units
  std::vector<std::array<int32_t, 4>> tets_;
  std::vector<uint16_t> mats_;

  bool meshed(uint32_t l) const { return l != kOutside && l < 65536 && (l != 0 || prm_.dc.mesh_background); }
  uint32_t lab(const Vec3i& p) const {
    for (int a = 0; a < 3; ++a)
      if (p[static_cast<std::size_t>(a)] < 0 || p[static_cast<std::size_t>(a)] >= P_[static_cast<std::size_t>(a)]) return kOutside;
    return L_[L_.index(p[0], p[1], p[2])];
  }
  static Vec3i plus(Vec3i p, int a, int64_t by) {
    p[static_cast<std::size_t>(a)] += by;
    return p;
  }
  Ref lattice(const Vec3i& D) const { return D[0] + X_[0] * (D[1] + X_[1] * D[2]); }
  Ref grid_point(const Vec3i& p) const { return lattice({2 * p[0] + 1, 2 * p[1] + 1, 2 * p[2] + 1}); }
  Ref corner_point(const Vec3i& k) const { return lattice({2 * k[0], 2 * k[1], 2 * k[2]}); }
  bool corner_used(const Vec3i& k) const { return oct_->corner_used(k); }

  Eigen::Vector3d position(Ref r) const {
    if (r >= 0) {
      const int64_t x = r % X_[0], y = (r / X_[0]) % X_[1], z = r / (X_[0] * X_[1]);
      return 0.5 * Eigen::Vector3d(static_cast<double>(x - 1), static_cast<double>(y - 1), static_cast<double>(z - 1));
    }
    const int64_t g = -r - 1, slot = g % 4, n = (g / 4) % 3, pi = g / 12;
    const auto p = L_.coords(pi);
    const int u = static_cast<int>((n + 1) % 3), v = static_cast<int>((n + 2) % 3);
    const Eigen::Vector3d P(static_cast<double>(p[0]), static_cast<double>(p[1]), static_cast<double>(p[2]));
    const Eigen::Vector3d f = P + 0.5 * (Eigen::Vector3d::Unit(u) + Eigen::Vector3d::Unit(v));
    static constexpr std::array<std::array<int, 2>, 4> uv{{{0, 0}, {1, 0}, {1, 1}, {0, 1}}};
    const Eigen::Vector3d q = P + uv[static_cast<std::size_t>(slot)][0] * Eigen::Vector3d::Unit(u) +
                              uv[static_cast<std::size_t>(slot)][1] * Eigen::Vector3d::Unit(v);
    return f + prm_.dc.bridge_fraction * (q - f);
  }

  int32_t add_vertex(const Eigen::Vector3d& x) {
    HEWMESH_ASSERT(pos_.size() < static_cast<std::size_t>(INT32_MAX), "too many vertices for 32-bit indices");
    pos_.push_back(x);
    return static_cast<int32_t>(pos_.size() - 1);
  }
  int32_t resolve(Ref r) {
    int32_t* s;
    if (r >= 0) {
      s = &vid_[static_cast<std::size_t>(r)];
    } else {
      s = &gid_.try_emplace(r, -1).first->second;
    }
    if (*s < 0) *s = add_vertex(position(r));
    return *s;
  }
  int32_t existing(Ref r) const { return vid_[static_cast<std::size_t>(r)]; }

  void emit(int32_t a, int32_t b, int32_t c, int32_t d, uint32_t l) {
    const auto P = [&](int32_t i) -> const Eigen::Vector3d& { return pos_[static_cast<std::size_t>(i)]; };
    const double v = core::signed_volume(P(a), P(b), P(c), P(d));
    HEWMESH_ASSERT(v != 0, "adaptive dual contouring produced a flat tet");
    if (v < 0) std::swap(c, d);
    tets_.push_back({a, b, c, d});
    mats_.push_back(static_cast<uint16_t>(l));
  }

  // Step 1: the uniform mesher's ambiguities: bridged faces (their pulled corners' voxels) and cored
  // cells (their voxels that the core reaches) are meshed as it does.
  void find_ambiguities(std::vector<uint8_t>& dc, DualContourTetReport& rep) {
    dc.assign(static_cast<std::size_t>(L_.size()), 0);
    cored_.assign(static_cast<std::size_t>(L_.size()), 0);
    for (int64_t z = 0; z < P_[2]; ++z)
      for (int64_t y = 0; y < P_[1]; ++y)
        for (int64_t x = 0; x < P_[0]; ++x) {
          const Vec3i p{x, y, z};
          for (int n = 0; n < 3; ++n) {
            const int u = (n + 1) % 3, v = (n + 2) % 3;
            if (p[static_cast<std::size_t>(u)] + 1 >= P_[static_cast<std::size_t>(u)] ||
                p[static_cast<std::size_t>(v)] + 1 >= P_[static_cast<std::size_t>(v)])
              continue;
            const std::array<Vec3i, 4> q{p, plus(p, u, 1), plus(plus(p, u, 1), v, 1), plus(p, v, 1)};
            const std::array<uint32_t, 4> l{lab(q[0]), lab(q[1]), lab(q[2]), lab(q[3])};
            const int d = detail::face_bridge(l);
            if (d < 0 || !(meshed(l[0]) || meshed(l[1]) || meshed(l[2]) || meshed(l[3]))) continue;
            rep.bridged_faces++;
            // Only the two pulled corners' voxels hold another material (the bridge wedge); the bridged
            // label's voxels stay whole and are fanned where the wedges touch them.
            for (int k = 1 - d; k < 4; k += 2)
              dc[static_cast<std::size_t>(L_.index(q[static_cast<std::size_t>(k)][0], q[static_cast<std::size_t>(k)][1], q[static_cast<std::size_t>(k)][2]))] = 1;
          }
          if (x + 1 >= P_[0] || y + 1 >= P_[1] || z + 1 >= P_[2]) continue;
          const int64_t c = L_.index(x, y, z);
          std::array<uint32_t, 8> l;
          bool mixed = false, any = false;
          for (int b = 0; b < 8; ++b) {
            l[static_cast<std::size_t>(b)] = L_[L_.corner(c, b)];
            mixed = mixed || l[static_cast<std::size_t>(b)] != l[0];
            any = any || meshed(l[static_cast<std::size_t>(b)]);
          }
          if (!mixed || !any || !detail::needs_core(l)) continue;
          cored_[static_cast<std::size_t>(c)] = 1;
          rep.cored_cells++;
          // A corner's octant is untouched by the core when no lifted corner shares a cell face with it,
          // i.e. only the opposite corner is lifted: no prism, inner copy or split face reaches its voxel,
          // whose part of the cell is then its own label's cone from the centre, as in an uncored cell.
          // That voxel is left to the octree (unless another ambiguity claims it).
          const uint32_t lift = core_lift(c).lift;
          for (int b = 0; b < 8; ++b)
            if (lift != (1u << (b ^ 7))) dc[static_cast<std::size_t>(L_.corner(c, b))] = 1;
        }
  }

  // Step 2's input: the octree class of every voxel (DC voxels stay leaves of their own).
  std::vector<uint32_t> voxel_classes() const {
    std::vector<uint32_t> c(static_cast<std::size_t>(L_.size()));
    for (int64_t v = 0; v < L_.size(); ++v) {
      const uint32_t l = L_[v];
      c[static_cast<std::size_t>(v)] = dc_[static_cast<std::size_t>(v)] ? kMixed : meshed(l) ? l : kUnmeshed;
    }
    return c;
  }

  // --- Step 4: DC voxels, the uniform mesher's tets inside voxel q -----------------------------------
  struct Tri {
    std::array<Ref, 3> v;
    uint32_t label;
    int corner;  // the grid face's corner whose component it belongs to (a bridge wedge's: a bridged corner)
  };

  // The midpoint of edge k of grid face (p, n) (corners in cyclic order p, p+u, p+u+v, p+v; edge k joins
  // corners k and k+1): a voxel face centre.
  Ref edge_midpoint(const Vec3i& p, int n, int k) const {
    const int u = (n + 1) % 3, v = (n + 2) % 3;
    static constexpr std::array<std::array<int, 2>, 4> lower{{{0, 0}, {1, 0}, {0, 1}, {0, 0}}};
    const Vec3i lo = plus(plus(p, u, lower[static_cast<std::size_t>(k)][0]), v, lower[static_cast<std::size_t>(k)][1]);
    Vec3i D{2 * lo[0] + 1, 2 * lo[1] + 1, 2 * lo[2] + 1};
    D[static_cast<std::size_t>(k % 2 == 0 ? u : v)] += 1;
    return lattice(D);
  }

  // The uniform mesher splits the grid face (p, n) into triangles; these are the ones in the quadrant of
  // its corner j (the part inside corner j's voxel), with its interior edges' triangles halved at the
  // edge midpoint (the voxel face centre).
  void quadrant(const Vec3i& p, int n, int j, std::vector<Tri>& out) const {
    out.clear();
    const int u = (n + 1) % 3, v = (n + 2) % 3;
    const std::array<Vec3i, 4> q{p, plus(p, u, 1), plus(plus(p, u, 1), v, 1), plus(p, v, 1)};
    const std::array<uint32_t, 4> l{lab(q[0]), lab(q[1]), lab(q[2]), lab(q[3])};
    const int d = detail::face_bridge(l);
    const Ref F = lattice({2 * p[0] + 1 + (u == 0 || v == 0), 2 * p[1] + 1 + (u == 1 || v == 1), 2 * p[2] + 1 + (u == 2 || v == 2)});
    const Ref Q = grid_point(q[static_cast<std::size_t>(j)]);
    const uint32_t lj = l[static_cast<std::size_t>(j)];
    for (int k : {j, (j + 3) % 4}) {
      const int k1 = (k + 1) % 4;
      const Ref M = edge_midpoint(p, n, k);
      const bool interior = l[static_cast<std::size_t>(k)] == l[static_cast<std::size_t>(k1)];
      const bool pulled = d >= 0 && (j % 2) != d && !interior;
      const int other = k == j ? k1 : k;
      if (interior && whole_edge(q[static_cast<std::size_t>(j)], q[static_cast<std::size_t>(other)])) {
        // Both voxels are meshed here: the uniform mesher's whole triangle, from the lower-index one.
        if (L_.index(q[static_cast<std::size_t>(j)][0], q[static_cast<std::size_t>(j)][1], q[static_cast<std::size_t>(j)][2]) <
            L_.index(q[static_cast<std::size_t>(other)][0], q[static_cast<std::size_t>(other)][1], q[static_cast<std::size_t>(other)][2]))
          out.push_back({{Q, grid_point(q[static_cast<std::size_t>(other)]), F}, lj, j});
      } else if (!pulled) {
        out.push_back({{Q, M, F}, lj, j});
      } else {
        const Ref G = -(1 + (4 * (3 * L_.index(p[0], p[1], p[2]) + n) + j));
        out.push_back({{Q, M, G}, lj, j});
        out.push_back({{G, M, F}, l[static_cast<std::size_t>(d)], d});
      }
    }
  }

  // Whether the grid edge between voxels a and b (same label) stays whole, as the uniform mesher has it:
  // when both are DC voxels no octree leaf sees the voxel face between them. Otherwise its tets are
  // halved at the edge midpoint so that each voxel holds its own.
  bool in_grid(const Vec3i& p) const {
    return p[0] >= 0 && p[1] >= 0 && p[2] >= 0 && p[0] < P_[0] && p[1] < P_[1] && p[2] < P_[2];
  }
  bool whole_edge(const Vec3i& a, const Vec3i& b) const {
    if (!in_grid(a) || !in_grid(b)) return false;
    return dc_[static_cast<std::size_t>(L_.index(a[0], a[1], a[2]))] && dc_[static_cast<std::size_t>(L_.index(b[0], b[1], b[2]))];
  }

  bool is_cell(const Vec3i& c) const {
    return c[0] >= 0 && c[1] >= 0 && c[2] >= 0 && c[0] + 1 < P_[0] && c[1] + 1 < P_[1] && c[2] + 1 < P_[2];
  }

  // The uniform mesher's tets in voxel qv, one grid face (p, n) through its centre at a time. A face the
  // uniform mesher leaves whole (not bridged, no cored cell beside it) gives its diamond and pyramid
  // halves (q, m, c, c') on the voxel's side of m; a split face gives the cones (or, for a cored cell,
  // prisms and core cones) on the triangles of the voxel's quadrant.
  // Which of the voxel's six faces (2 * axis + (side > 0)) are "plain": none of the four grid faces
  // through its edges is split (bridged or beside a cored cell) and it is not the middle of a whole
  // diamond between two DC voxels of one label. The uniform mesher fans such a face from its centre into
  // four pyramids (q, m, c, c') of q's label; they are merged into the two cones (q, triangle) on its
  // min-max diagonal, which is how the leaf on the other side triangulates it (Kuhn cells stay Kuhn).
  std::array<bool, 6> plain_faces(const Vec3i& qv) {
    std::array<int, 6> unsplit{};
    for (int n = 0; n < 3; ++n)
      for (int h = 0; h < 4; ++h) {
        const int u = (n + 1) % 3, v = (n + 2) % 3, du = h & 1, dv = h >> 1;
        const Vec3i p = plus(plus(qv, u, -du), v, -dv);
        if (!dc_face_unsplit(p, n)) continue;
        // The face's two edges at q lead to q's neighbours along u and along v.
        unsplit[static_cast<std::size_t>(2 * u + (du == 0))]++;
        unsplit[static_cast<std::size_t>(2 * v + (dv == 0))]++;
      }
    std::array<bool, 6> plain{};
    for (int f = 0; f < 6; ++f) {
      const Vec3i nb = plus(qv, f / 2, (f & 1) ? 1 : -1);
      plain[static_cast<std::size_t>(f)] = unsplit[static_cast<std::size_t>(f)] == 4 && in_grid(nb) &&
                                           !(lab(nb) == lab(qv) && whole_edge(qv, nb));
    }
    return plain;
  }
  // A grid face is split unless it is unbridged and each cell beside it is uncored or "quiet" on it: no
  // lifted triangle and no split vertex there, so that the cored cell's cones over its triangles are
  // single tets from the centre, as in an uncored cell. Its tets are then the pyramids and diamonds
  // (q, m, c, c') of an unsplit face, the same regions as the cones from both sides (same interfaces).
  bool dc_face_unsplit(const Vec3i& p, int n) {
    const int u = (n + 1) % 3, v = (n + 2) % 3;
    const std::array<uint32_t, 4> l{lab(p), lab(plus(p, u, 1)), lab(plus(plus(p, u, 1), v, 1)), lab(plus(p, v, 1))};
    if (detail::face_bridge(l) >= 0) return false;
    for (int side = 0; side < 2; ++side) {
      const Vec3i c = side == 0 ? plus(p, n, -1) : p;  // the face is the upper side of the first cell
      if (!is_cell(c)) return false;
      const int64_t ci = L_.index(c[0], c[1], c[2]);
      if (cored_[static_cast<std::size_t>(ci)] && !quiet_face(ci, c, n, 1 - side)) return false;
    }
    return true;
  }

  // Whether cored cell ci (lowest grid point cc) has no lifted triangle and no split vertex on its face
  // normal to n on side s (0 lower, 1 upper); cached per cell and face. (A face without a lifted corner has
  // neither, since a lifted corner's triangles and wedges lie on its own three faces; both are checked.)
  bool quiet_face(int64_t ci, const Vec3i& cc, int n, int s) {
    auto [it, fresh] = quiet_.try_emplace(6 * ci + 2 * n + s, false);
    if (!fresh) return it->second;
    const detail::CoreLift& lift = core_lift(ci);
    const std::vector<Ref>& split_v = split_vertices(ci, cc, lift);
    std::vector<Tri> tris;
    bool quiet = true;
    for (int j = 0; j < 4 && quiet; ++j) {
      quadrant(plus(cc, n, s), n, j, tris);
      for (const auto& t : tris) {
        quiet = quiet && !lift.lifted(detail::face_corner_in_cell(n, s, t.corner));
        for (Ref r : t.v) quiet = quiet && !std::binary_search(split_v.begin(), split_v.end(), r);
      }
    }
    it->second = quiet;
    return quiet;
  }

  const detail::CoreLift& core_lift(int64_t ci) {
    auto [it, fresh] = lift_.try_emplace(ci);
    if (fresh) {
      std::array<uint32_t, 8> cl;
      for (int b = 0; b < 8; ++b) cl[static_cast<std::size_t>(b)] = L_[L_.corner(ci, b)];
      it->second = detail::choose_core(cl, [&](uint32_t x) { return meshed(x); });
      lifted_corners_ += __builtin_popcount(it->second.lift);
    }
    return it->second;
  }

  // A DC voxel's tets: the two cones on each plain face, then for each of the 12 grid faces through its
  // grid point (p, n; q is corner j of it) the tets on the voxel's side.
  void emit_dc_voxel(const Vec3i& qv) {
    const auto plain = plain_faces(qv);
    if (meshed(lab(qv)))
      for (int f = 0; f < 6; ++f)
        if (plain[static_cast<std::size_t>(f)]) emit_plain_face(qv, f);
    for (int n = 0; n < 3; ++n)
      for (int h = 0; h < 4; ++h) {
        const int u = (n + 1) % 3, v = (n + 2) % 3, du = h & 1, dv = h >> 1;
        const Vec3i p = plus(plus(qv, u, -du), v, -dv);
        const int j = dv == 0 ? du : 3 - du;  // q's corner index: (0,0)->0, (1,0)->1, (1,1)->2, (0,1)->3
        if (dc_face_unsplit(p, n)) emit_unsplit_face(qv, p, n, j, plain);
        else emit_split_face(p, n, j);
      }
  }

  // The two cones (q, triangle) on plain face f's min-max diagonal (see plain_faces).
  void emit_plain_face(const Vec3i& qv, int f) {
    const Ref Q = grid_point(qv);
    const int a = f / 2, u = (a + 1) % 3, v = (a + 2) % 3;
    const Vec3i c0 = plus(qv, a, f & 1);
    const std::array<Ref, 4> c{corner_point(c0), corner_point(plus(c0, u, 1)), corner_point(plus(plus(c0, u, 1), v, 1)),
                               corner_point(plus(c0, v, 1))};
    const std::size_t d = even_atom(c0, 1) ? 0 : 1;  // the diagonal c[d]-c[d + 2], as atom() has it
    emit(resolve(Q), resolve(c[d]), resolve(c[d + 1]), resolve(c[d + 2]), lab(qv));
    emit(resolve(Q), resolve(c[d]), resolve(c[d + 2]), resolve(c[(d + 3) % 4]), lab(qv));
  }

  // The centres of the two cells beside grid face (p, n) (below, then above), on the doubled lattice.
  std::array<Ref, 2> cell_centres(const Vec3i& p, int n) const {
    const std::array<Vec3i, 2> cell{plus(p, n, -1), p};
    return {lattice({2 * cell[0][0] + 2, 2 * cell[0][1] + 2, 2 * cell[0][2] + 2}),
            lattice({2 * cell[1][0] + 2, 2 * cell[1][1] + 2, 2 * cell[1][2] + 2})};
  }

  // An unsplit grid face (p, n): the halves (q, m, c, c') of its pyramids on the voxel's side of the edge
  // midpoints m, or the whole diamond between two DC voxels of one label; faces merged into plain cones
  // are skipped.
  void emit_unsplit_face(const Vec3i& qv, const Vec3i& p, int n, int j, const std::array<bool, 6>& plain) {
    const int u = (n + 1) % 3, v = (n + 2) % 3;
    const std::array<Vec3i, 4> q{p, plus(p, u, 1), plus(plus(p, u, 1), v, 1), plus(p, v, 1)};
    const std::array<uint32_t, 4> l{lab(q[0]), lab(q[1]), lab(q[2]), lab(q[3])};
    const uint32_t lj = l[static_cast<std::size_t>(j)];
    if (!is_cell(plus(p, n, -1)) || !is_cell(p) || !meshed(lj)) return;
    const Ref Q = grid_point(qv);
    const std::array<Ref, 2> centre = cell_centres(p, n);
    for (int k : {j, (j + 3) % 4}) {
      const int other = k == j ? (k + 1) % 4 : k;
      const Vec3i& qo = q[static_cast<std::size_t>(other)];
      int f = 0;
      for (int a = 0; a < 3; ++a)
        if (qo[static_cast<std::size_t>(a)] != qv[static_cast<std::size_t>(a)]) f = 2 * a + (qo[static_cast<std::size_t>(a)] > qv[static_cast<std::size_t>(a)]);
      if (plain[static_cast<std::size_t>(f)]) continue;  // merged into the plain face's cones
      if (l[static_cast<std::size_t>(other)] == lj && whole_edge(qv, qo)) {
        // The uniform mesher's whole diamond tet, from the lower-index voxel.
        if (L_.index(qv[0], qv[1], qv[2]) < L_.index(qo[0], qo[1], qo[2]))
          emit(resolve(Q), resolve(grid_point(qo)), resolve(centre[0]), resolve(centre[1]), lj);
        continue;
      }
      emit(resolve(Q), resolve(edge_midpoint(p, n, k)), resolve(centre[0]), resolve(centre[1]), lj);
    }
  }

  // A split grid face (p, n): on each side, the cones from the cell centre over the triangles of corner
  // j's quadrant, or for a cored cell the prisms and core cones (its core is coned to all six faces,
  // meshed corners or not).
  void emit_split_face(const Vec3i& p, int n, int j) {
    const int u = (n + 1) % 3, v = (n + 2) % 3;
    const std::array<uint32_t, 4> l{lab(p), lab(plus(p, u, 1)), lab(plus(plus(p, u, 1), v, 1)), lab(plus(p, v, 1))};
    const bool any = meshed(l[0]) || meshed(l[1]) || meshed(l[2]) || meshed(l[3]);
    const std::array<Vec3i, 2> cell{plus(p, n, -1), p};
    const std::array<Ref, 2> centre = cell_centres(p, n);
    std::vector<Tri> tris;
    quadrant(p, n, j, tris);
    for (int s = 0; s < 2; ++s) {
      const Vec3i& cs = cell[static_cast<std::size_t>(s)];
      if (!is_cell(cs)) continue;
      const Ref c = centre[static_cast<std::size_t>(s)];
      const int64_t ci = L_.index(cs[0], cs[1], cs[2]);
      if (!cored_[static_cast<std::size_t>(ci)]) {
        if (!any) continue;
        for (const auto& t : tris)
          if (meshed(t.label)) emit(resolve(c), resolve(t.v[0]), resolve(t.v[1]), resolve(t.v[2]), t.label);
        continue;
      }
      const detail::CoreLift& lift = core_lift(ci);
      const uint32_t core = lift.core;
      const std::vector<Ref>& split_v = split_vertices(ci, cs, lift);
      const std::size_t before = tets_.size();
      for (const auto& t : tris) {
        // The face is the upper one of cell[0], the lower one of cell[1].
        if (!lift.lifted(detail::face_corner_in_cell(n, 1 - s, t.corner))) {
          if (meshed(t.label)) emit_core_cone(ci, c, t, split_v);
          continue;
        }
        if (meshed(t.label)) emit_prism(ci, c, t);
        if (meshed(core)) emit(resolve(c), inner(ci, c, t.v[0]), inner(ci, c, t.v[1]), inner(ci, c, t.v[2]), core);
      }
      cored_tets_ += static_cast<int64_t>(tets_.size() - before);
    }
  }

  // The uniform mesher gives every boundary triangle of a cored cell a prism of its label and a cone to its
  // inner copy, of the core label for a lifted corner (detail::choose_core), else of its own label. For a
  // triangle that is not lifted both are its own label's, so the two are one cone from the centre,
  // subdivided only where a vertex has an inner copy (a "split" vertex: one of a lifted triangle), so that
  // every face matches the prisms' and core cones' beside it: 1 tet for no split vertex, 2 for one, 3 for
  // two, the uniform 4 for three. The material boundaries are unchanged.
  const std::vector<Ref>& split_vertices(int64_t ci, const Vec3i& cc, const detail::CoreLift& lift) {
    auto [it, fresh] = split_.try_emplace(ci);
    if (!fresh) return it->second;
    std::vector<Ref>& out = it->second;
    std::vector<Tri> tris;
    for (int n = 0; n < 3; ++n)
      for (int s = 0; s < 2; ++s)
        for (int j = 0; j < 4; ++j) {
          quadrant(plus(cc, n, s), n, j, tris);
          for (const auto& t : tris)
            if (lift.lifted(detail::face_corner_in_cell(n, s, t.corner))) out.insert(out.end(), t.v.begin(), t.v.end());
        }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

  // (Despite the name: the cone of any triangle that is not lifted, core label or not.)
  void emit_core_cone(int64_t cell, Ref centre, const Tri& t, const std::vector<Ref>& split) {
    std::array<Ref, 3> sp{}, un{};
    int ns = 0, nu = 0;
    for (Ref r : t.v) {
      if (std::binary_search(split.begin(), split.end(), r)) sp[static_cast<std::size_t>(ns++)] = r;
      else un[static_cast<std::size_t>(nu++)] = r;
    }
    const int32_t X = resolve(centre);
    const uint32_t l = t.label;
    if (ns == 0) {
      emit(X, resolve(t.v[0]), resolve(t.v[1]), resolve(t.v[2]), l);
    } else if (ns == 1) {
      const int32_t a = resolve(sp[0]), a1 = inner(cell, centre, sp[0]), b = resolve(un[0]), c = resolve(un[1]);
      emit(X, a1, b, c, l);
      emit(a1, a, b, c, l);
    } else if (ns == 2) {
      // The quad (v, w, w', v') on the face (X, v, w) is split as the prism beside it splits it: v-w' for v < w.
      const Ref v = std::min(sp[0], sp[1]), w = std::max(sp[0], sp[1]);
      const int32_t c = resolve(un[0]), V = resolve(v), W = resolve(w), V1 = inner(cell, centre, v), W1 = inner(cell, centre, w);
      emit(X, V1, W1, c, l);
      emit(c, V, W, W1, l);
      emit(c, V, W1, V1, l);
    } else {
      emit_prism(cell, centre, t);
      emit(X, inner(cell, centre, t.v[0]), inner(cell, centre, t.v[1]), inner(cell, centre, t.v[2]), l);
    }
  }

  int32_t inner(int64_t cell, Ref centre, Ref r) {
    auto [it, fresh] = inner_.try_emplace({cell, r}, -1);
    if (fresh) {
      const Eigen::Vector3d c = position(centre);
      it->second = add_vertex(c + prm_.dc.core_radius * (position(r) - c));
    }
    return it->second;
  }

  // As the uniform mesher: the prism from a boundary triangle to its inner copy, split by the rule on
  // sorted vertex names so that the prisms beside it agree.
  void emit_prism(int64_t cell, Ref centre, const Tri& t) {
    std::array<Ref, 3> s = t.v;
    std::sort(s.begin(), s.end());
    const int32_t a = resolve(s[0]), b = resolve(s[1]), c = resolve(s[2]);
    const int32_t a1 = inner(cell, centre, s[0]), b1 = inner(cell, centre, s[1]), c1 = inner(cell, centre, s[2]);
    emit(a, b, c, c1, t.label);
    emit(a, b, b1, c1, t.label);
    emit(a, a1, b1, c1, t.label);
  }

  // --- Step 5: single-material leaves -----------------------------------------------------------------
  // Vertices strictly inside the edge from voxel corner `start` along `axis` of length len, in order:
  // octree corners at its midpoints (recursively) and, on a voxel edge, the uniform mesher's face centre
  // when a DC voxel made it.
  void edge_points(const Vec3i& start, int axis, int64_t len, std::vector<Ref>& out) const {
    if (len == 1) {
      Vec3i D{2 * start[0], 2 * start[1], 2 * start[2]};
      D[static_cast<std::size_t>(axis)] += 1;
      const Ref F = lattice(D);
      if (existing(F) >= 0) out.push_back(F);
      return;
    }
    const Vec3i m = plus(start, axis, len / 2);
    if (!corner_used(m)) return;
    edge_points(start, axis, len / 2, out);
    out.push_back(corner_point(m));
    edge_points(m, axis, len / 2, out);
  }

  // A plain atom (a square of side s, lowest corner c0) is split by the diagonal of the alternating 5-tet
  // cube split: through c0 (min-max) when the cube of side s on its upper side, c0 / s, is even
  // (x + y + z), else the other one. Both cubes beside it (one even, one odd) have it as an edge of their
  // central tet, so every leaf with six plain faces is 5 tets.
  static bool even_atom(const Vec3i& c0, int64_t s) { return ((c0[0] / s + c0[1] / s + c0[2] / s) & 1) == 0; }

  // The triangles of the atom with lowest voxel corner c0, side s, normal a; returns whether it is plain
  // (split by its min-max diagonal). *fans gets the atom corners k (bit k; corners in cyclic order c0,
  // c0 + u, c0 + u + v, c0 + v) from which every triangle is a fan: both ends of a plain atom's diagonal,
  // the apex of a fan from a corner, none for a fan from a midpoint or the centre.
  // A non-plain atom (hanging octree corners or uniform edge points on its edges) is fanned from one of its
  // polygon's vertices into n - 2 triangles: a corner whose two edges have no point (the diagonal's ends
  // first), else the first edge point (2:1 balance leaves at most one point on an edge). Only the face of a
  // DC voxel, whose centre the uniform mesher's tets use, is still fanned from its centre. The choice
  // depends on the atom alone, so both leaves beside it triangulate it alike.
  bool atom(const Vec3i& c0, int64_t s, int a, std::vector<std::array<Ref, 3>>& tris, int* fans = nullptr) const {
    const int u = (a + 1) % 3, v = (a + 2) % 3;
    const std::array<Vec3i, 4> c{c0, plus(c0, u, s), plus(plus(c0, u, s), v, s), plus(c0, v, s)};
    std::vector<Ref> poly;
    std::vector<Ref> pts;
    std::array<std::size_t, 5> at{};  // index of corner k in poly (at[4] = poly.size())
    bool plain = true;
    for (int k = 0; k < 4; ++k) {
      at[static_cast<std::size_t>(k)] = poly.size();
      poly.push_back(corner_point(c[static_cast<std::size_t>(k)]));
      pts.clear();
      // Edges in cyclic order: c0c1 (u at c0), c1c2 (v at c1), c2c3 (u at c3, reversed), c3c0 (v at c0, reversed).
      if (k == 0) edge_points(c[0], u, s, pts);
      if (k == 1) edge_points(c[1], v, s, pts);
      if (k == 2) edge_points(c[3], u, s, pts), std::reverse(pts.begin(), pts.end());
      if (k == 3) edge_points(c[0], v, s, pts), std::reverse(pts.begin(), pts.end());
      plain = plain && pts.empty();
      poly.insert(poly.end(), pts.begin(), pts.end());
    }
    at[4] = poly.size();
    Vec3i Dc{2 * c0[0], 2 * c0[1], 2 * c0[2]};
    Dc[static_cast<std::size_t>(u)] += s;
    Dc[static_cast<std::size_t>(v)] += s;
    const Ref centre = lattice(Dc);
    bool dc_face = false;
    if (s == 1) {
      const int32_t m = existing(centre);
      dc_face = m >= 0 && m < n_dc_;  // the face of a DC voxel is fanned from its centre
    }
    const std::size_t d = even_atom(c0, s) ? 0 : 1;
    if (fans) *fans = 0;
    if (plain && !dc_face) {
      tris.push_back({poly[d], poly[d + 1], poly[d + 2]});
      tris.push_back({poly[d], poly[d + 2], poly[(d + 3) % 4]});
      if (fans) *fans = (1 << d) | (1 << (d + 2));
      return true;
    }
    const std::size_t n = poly.size();
    if (!dc_face) {
      // Edge k has points iff corner k + 1 does not follow corner k directly in poly.
      auto free_edge = [&](int k) { return at[static_cast<std::size_t>(k) + 1] == at[static_cast<std::size_t>(k)] + 1; };
      std::size_t apex = n;
      int apex_corner = -1;
      // The diagonal's end whose u and v are odd multiples of s first: it is the centre of the face of the
      // leaf of side 2s that this atom may be a quarter of, so that leaf can be coned from there.
      const auto& e = c[d];
      const bool odd = ((e[static_cast<std::size_t>(u)] / s) & 1) && ((e[static_cast<std::size_t>(v)] / s) & 1);
      const int first = odd ? static_cast<int>(d) : static_cast<int>(d + 2), second = odd ? static_cast<int>(d + 2) : static_cast<int>(d);
      for (int k : {first, second, static_cast<int>(d + 1), static_cast<int>((d + 3) % 4)})
        if (free_edge(k) && free_edge((k + 3) % 4)) {
          apex = at[static_cast<std::size_t>(k)], apex_corner = k;
          break;
        }
      if (apex == n)
        for (std::size_t i = 0; i < n; ++i)
          if (std::find(at.begin(), at.begin() + 4, i) == at.begin() + 4) {
            apex = i;
            break;
          }
      for (std::size_t i = 1; i + 1 < n; ++i) tris.push_back({poly[apex], poly[(apex + i) % n], poly[(apex + i + 1) % n]});
      if (fans && apex_corner >= 0) *fans = 1 << apex_corner;
      return false;
    }
    for (std::size_t i = 0; i < n; ++i) tris.push_back({centre, poly[i], poly[(i + 1) % n]});
    return false;
  }

  // The triangles of a leaf's six faces (per face 2 * axis + side): the atoms of the face, or of the four
  // quarter faces where the neighbour beyond it is refined. plain: the face is one plain atom; fans: the
  // cube corners (bits) from which the face's triangles are a fan.
  struct LeafFaces {
    std::array<std::vector<std::array<Ref, 3>>, 6> tris;
    std::array<bool, 6> plain{};
    std::array<uint8_t, 6> fans{};
  };

  LeafFaces leaf_faces(int k, const Vec3i& b, const Vec3i& o, int64_t s) const {
    LeafFaces lf;
    for (int a = 0; a < 3; ++a)
      for (int side = 0; side < 2; ++side) {
        const auto f = static_cast<std::size_t>(2 * a + side);
        const Vec3i fo = plus(o, a, side * s);
        const Vec3i nb = plus(b, a, side ? 1 : -1);
        const int u = (a + 1) % 3, v = (a + 2) % 3;
        if (k > 0 && oct_->in(k, nb) && oct_->refined(k, nb)) {
          for (int h = 0; h < 4; ++h) atom(plus(plus(fo, u, (h & 1) * s / 2), v, (h >> 1) * s / 2), s / 2, a, lf.tris[f]);
          continue;
        }
        int fan = 0;
        lf.plain[f] = atom(fo, s, a, lf.tris[f], &fan);
        static constexpr std::array<std::array<int, 2>, 4> uv{{{0, 0}, {1, 0}, {1, 1}, {0, 1}}};
        for (int kk = 0; kk < 4; ++kk)
          if (fan & (1 << kk))
            lf.fans[f] |= static_cast<uint8_t>(
                1u << ((side << a) | (uv[static_cast<std::size_t>(kk)][0] << u) | (uv[static_cast<std::size_t>(kk)][1] << v)));
      }
    return lf;
  }

  // The cone from a corner A whose three faces are single atoms fanned from A (plain ones have A on their
  // diagonal): it is the union of the cones from A over the other three faces, whose triangles on A's
  // faces are exactly those fans. The corner with the fewest triangles on its far faces, or -1; count
  // gets that number.
  static int best_corner_cone(const LeafFaces& lf, std::size_t& count) {
    int best = -1;
    for (int c = 0; c < 8; ++c) {
      bool ok = true;
      std::size_t n = 0;
      for (int a = 0; a < 3; ++a) {
        ok = ok && (lf.fans[static_cast<std::size_t>(2 * a + ((c >> a) & 1))] >> c & 1);
        n += lf.tris[static_cast<std::size_t>(2 * a + (1 - ((c >> a) & 1)))].size();
      }
      if (ok && (best < 0 || n < count)) best = c, count = n;
    }
    return best;
  }

  // The centre of face f of the leaf at o, side s, on the doubled lattice (a voxel face centre for s = 1).
  Ref face_centre(const Vec3i& o, int64_t s, int f) const {
    const int a = f / 2;
    Vec3i D{2 * o[0] + s, 2 * o[1] + s, 2 * o[2] + s};
    D[static_cast<std::size_t>(a)] = 2 * (o[static_cast<std::size_t>(a)] + (f & 1) * s);
    return lattice(D);
  }

  // The cone from the centre X of a face all of whose triangles have X as a vertex (a face of four plain
  // atoms is such a pinwheel around its centre; so is a face fanned from its centre): the union of the
  // cones from X over the other five faces. The face with the fewest such tets, or -1; count gets that.
  int best_face_cone(const LeafFaces& lf, const Vec3i& o, int64_t s, std::size_t& count) const {
    int best = -1;
    std::size_t total = 0;
    for (const auto& ft : lf.tris) total += ft.size();
    for (int f = 0; f < 6; ++f) {
      const int a = f / 2, u = (a + 1) % 3, v = (a + 2) % 3;
      const Ref X = s > 1 ? corner_point(plus(plus(plus(o, a, (f & 1) * s), u, s / 2), v, s / 2)) : face_centre(o, s, f);
      const auto& ft = lf.tris[static_cast<std::size_t>(f)];
      if (ft.empty()) continue;
      bool all = true;
      for (const auto& t : ft) all = all && (t[0] == X || t[1] == X || t[2] == X);
      if (!all) continue;
      const std::size_t n = total - ft.size();
      if (best < 0 || n < count) best = f, count = n;
    }
    return best;
  }

  // The cone from apex over the triangles of the faces in `faces` (bits).
  void emit_cone(int32_t apex, const LeafFaces& lf, unsigned faces, uint32_t label) {
    for (int g = 0; g < 6; ++g)
      if (faces >> g & 1)
        for (const auto& t : lf.tris[static_cast<std::size_t>(g)]) emit(apex, resolve(t[0]), resolve(t[1]), resolve(t[2]), label);
  }

  // A leaf is split into the 5 tets of the alternating cube split (a central tet and four corner tets)
  // when its six faces are single plain atoms. Otherwise it is the cheaper of the best corner cone and
  // the best face-centre cone, or else coned from its centre.
  void emit_leaf(int k, const Vec3i& b, uint32_t label, DualContourTetReport& rep) {
    const int64_t s = int64_t{1} << k;
    const Vec3i o{b[0] * s, b[1] * s, b[2] * s};
    const LeafFaces lf = leaf_faces(k, b, o, s);
    // The central tet's corners: even offset sum in an even cube, odd in an odd one.
    const int par = static_cast<int>((b[0] + b[1] + b[2]) & 1);
    auto corner = [&](int c) { return corner_point({o[0] + (c & 1) * s, o[1] + ((c >> 1) & 1) * s, o[2] + ((c >> 2) & 1) * s}); };
    auto central = [&](int c) { return (((c & 1) + ((c >> 1) & 1) + ((c >> 2) & 1)) & 1) == par; };
    if (std::all_of(lf.plain.begin(), lf.plain.end(), [](bool p) { return p; })) {
      rep.kuhn_cells++;
      std::array<int32_t, 4> ct{};
      int nc = 0;
      for (int c = 0; c < 8; ++c)
        if (central(c)) ct[static_cast<std::size_t>(nc++)] = resolve(corner(c));
      emit(ct[0], ct[1], ct[2], ct[3], label);
      for (int c = 0; c < 8; ++c)
        if (!central(c)) emit(resolve(corner(c)), resolve(corner(c ^ 1)), resolve(corner(c ^ 2)), resolve(corner(c ^ 4)), label);
      return;
    }
    std::size_t corner_count = 0, face_count = 0;
    const int best = best_corner_cone(lf, corner_count);
    const int best_face = best_face_cone(lf, o, s, face_count);
    if (best_face >= 0 && (best < 0 || face_count < corner_count)) {
      rep.corner_coned_cells++;
      const std::size_t before = tets_.size();
      emit_cone(resolve(face_centre(o, s, best_face)), lf, 0x3Fu & ~(1u << best_face), label);
      rep.corner_coned_tets += static_cast<int64_t>(tets_.size() - before);
      return;
    }
    if (best >= 0) {
      rep.corner_coned_cells++;
      const std::size_t before = tets_.size();
      unsigned far = 0;
      for (int a = 0; a < 3; ++a) far |= 1u << (2 * a + (1 - ((best >> a) & 1)));
      emit_cone(resolve(corner(best)), lf, far, label);
      rep.corner_coned_tets += static_cast<int64_t>(tets_.size() - before);
      return;
    }
    rep.coned_cells++;
    const std::size_t before = tets_.size();
    emit_cone(resolve(lattice({2 * o[0] + s, 2 * o[1] + s, 2 * o[2] + s})), lf, 0x3Fu, label);
    rep.coned_tets += static_cast<int64_t>(tets_.size() - before);
  }
};

// The largest level k ≤ max_level whose leaf edge 2^k · h is at most mm (0 when even one voxel is longer).
int size_level(double mm, double h, int max_level) {
  int k = 0;
  while (k < max_level && std::ldexp(h, k + 1) <= mm * (1 + 1e-6)) ++k;  // 1 ppm: spacings stored as float32
  return k;
}

void check_sizes(const TissueSizes& ts) {
  const auto bad = [](double v) { return !std::isfinite(v) || v <= 0; };
  if (ts.default_size != 0 && bad(ts.default_size))
    fail(ErrorKind::InvalidInput, fmt::format("adaptive dual contouring: the default size must be a positive finite length in mm, got {}", ts.default_size));
  std::vector<uint8_t> seen(65536, 0);
  for (const auto& t : ts.sizes) {
    if (bad(t.mm))
      fail(ErrorKind::InvalidInput,
           fmt::format("adaptive dual contouring: the size of material {} must be a positive finite length in mm, got {}", t.material, t.mm));
    if (seen[t.material]++) fail(ErrorKind::InvalidInput, fmt::format("adaptive dual contouring: material {} has two sizes", t.material));
  }
}

// Per material label, its level cap from params.size; empty when no size is asked (max_level for all).
std::vector<int8_t> level_caps(const AdaptiveTetParams& p, double h) {
  if (p.size.empty()) return {};
  std::vector<int8_t> caps(65536, static_cast<int8_t>(p.size.default_size > 0 ? size_level(p.size.default_size, h, p.max_level) : p.max_level));
  for (const auto& t : p.size.sizes) caps[t.material] = static_cast<int8_t>(size_level(t.mm, h, p.max_level));
  return caps;
}

// report.tissue_sizes: per meshed material, the size asked and got and its tets' edges (world mm).
void fill_tissue_sizes(const TetMesh& m, const AdaptiveTetParams& p, double h, const std::vector<int8_t>& caps,
                       const std::vector<int8_t>& coarsest, DualContourTetReport& rep) {
  std::vector<int32_t> row(65536, -1);
  rep.tissue_sizes.clear();
  for (const auto& s : rep.materials) {
    row[s.material] = static_cast<int32_t>(rep.tissue_sizes.size());
    TissueSizeStats t;
    t.material = s.material;
    t.size_asked = p.size.default_size;
    for (const auto& z : p.size.sizes)
      if (z.material == s.material) t.size_asked = z.mm;
    t.level_cap = caps.empty() ? p.max_level : caps[s.material];
    t.leaf_edge = std::ldexp(h, t.level_cap);
    t.clamped = t.size_asked > 0 && t.size_asked * (1 + 1e-6) < h;  // as size_level compares
    t.coarsest_level = coarsest[s.material];
    rep.tissue_sizes.push_back(t);
  }
  std::vector<double> sum(rep.tissue_sizes.size(), 0.0);
  for (std::size_t i = 0; i < m.tets.size(); ++i) {
    const int32_t r = row[m.materials[i]];
    if (r < 0) continue;
    auto& t = rep.tissue_sizes[static_cast<std::size_t>(r)];
    const auto& T = m.tets[i];
    t.tets++;
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) {
        const double e = (m.vertices[static_cast<std::size_t>(T[static_cast<std::size_t>(a)])] -
                          m.vertices[static_cast<std::size_t>(T[static_cast<std::size_t>(b)])]).norm();
        sum[static_cast<std::size_t>(r)] += e;
        t.max_edge = std::max(t.max_edge, e);
      }
  }
  for (std::size_t r = 0; r < sum.size(); ++r)
    if (rep.tissue_sizes[r].tets > 0) rep.tissue_sizes[r].mean_edge = sum[r] / (6.0 * static_cast<double>(rep.tissue_sizes[r].tets));
}

}  // namespace

TetMesh dual_contour_tet_adaptive(const LabelVolume& labels, const AdaptiveTetParams& params, DualContourTetReport* report,
                                  const Progress& progress) {
  const core::Stopwatch t0;
  core::ProgressMeter meter(progress);
  const auto count = detail::check_dual_contour_input(labels, params.dc);
  if (params.dc.mass_centre_weight != 0)
    fail(ErrorKind::InvalidInput, "adaptive dual contouring: mass_centre_weight must be 0 (dual vertices at the "
                                  "cell centres keep every tet inside one voxel)");
  if (params.max_level < 0 || params.max_level > 12)
    fail(ErrorKind::InvalidInput, "adaptive dual contouring: max_level must be in 0..12, got " + std::to_string(params.max_level));
  check_sizes(params.size);
  const auto& sp = labels.grid.spacing;
  const double h = std::max({sp[0], sp[1], sp[2]});  // the longest voxel edge: sizes cap leaves along every axis
  const std::vector<int8_t> caps = level_caps(params, h);
  DualContourTetReport rep;
  TetMesh mesh;
  std::vector<int8_t> coarsest;
  {
    Adaptive b(labels, params, caps);
    b.run(rep, meter);
    meter.check_cancelled();
    coarsest = b.coarsest();
    mesh = b.finish(labels.grid);
  }
  detail::fill_material_stats(mesh, labels.grid, count, params.dc, rep);
  fill_tissue_sizes(mesh, params, h, caps, coarsest, rep);
  rep.seconds = t0.seconds();
  meter.report(1, "done");
  if (report) *report = std::move(rep);
  return mesh;
}

}  // namespace hewmesh::mesh
