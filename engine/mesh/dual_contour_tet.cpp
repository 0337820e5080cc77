#include <hewmesh/error.h>
#include <hewmesh/mesh/dual_contour_tet.h>

#include "dual_contour_ambiguity.h"
#include <hewmesh/core/tet_quality.h>
#include <hewmesh/core/material_volumes.h>
#include <hewmesh/core/progress_meter.h>
#include <hewmesh/core/stopwatch.h>

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <unordered_map>

namespace hewmesh::mesh {
namespace {

using detail::face_bridge;
using detail::needs_core;
constexpr uint32_t kOutside = 65536;  // label of the padding layer around the grid; never meshed

// A vertex named by what it is, before it has an index: a grid point, the midpoint of a grid edge,
// the centre of a grid face, or a bridge point g on a face diagonal (slot = face corner 0..3).
struct VRef {
  enum Kind : uint8_t { Grid, Edge, Face, Bridge } kind;
  int8_t axis;  // edge direction / face normal
  int8_t slot;  // bridge corner
  int64_t p;    // lower grid point (padded index)
  uint64_t key() const {
    return (static_cast<uint64_t>(p) << 6) | (static_cast<uint64_t>(axis) << 4) |
           (static_cast<uint64_t>(slot) << 2) | kind;
  }
};

struct FaceTri {
  std::array<VRef, 3> v;
  uint32_t label;
  int corner;  // the face corner whose component it belongs to (a bridge wedge's: a bridged corner)
};

class Builder {
 public:
  Builder(const LabelVolume& in, const DualContourTetParams& prm) : prm_(prm) {
    for (int a = 0; a < 3; ++a) P_[a] = in.grid.dims[static_cast<std::size_t>(a)] + 2;
    stride_ = {1, P_[0], P_[0] * P_[1]};
    const int64_t n = P_[0] * P_[1] * P_[2];
    lab_.assign(static_cast<std::size_t>(n), kOutside);
    const auto& d = in.grid.dims;
    for (int64_t z = 0; z < d[2]; ++z)
      for (int64_t y = 0; y < d[1]; ++y) {
        const uint16_t* src = in.data.data() + in.grid.index(0, y, z);
        uint32_t* dst = lab_.data() + index(1, y + 1, z + 1);
        for (int64_t x = 0; x < d[0]; ++x) dst[x] = src[x];
      }
    gid_.assign(static_cast<std::size_t>(n), -1);
    cid_.assign(static_cast<std::size_t>(n), -1);
    eid_.assign(static_cast<std::size_t>(3 * n), -1);
    fid_.assign(static_cast<std::size_t>(3 * n), -1);
    cored_.assign(static_cast<std::size_t>(n), 0);
  }

  // The stages in turn, cancellation checked between them.
  void run(DualContourTetReport& rep, core::ProgressMeter& meter) {
    int64_t meshed_points = 0;
    for (uint32_t l : lab_) meshed_points += meshed(l);
    tets_.reserve(static_cast<std::size_t>(16 * meshed_points));
    mats_.reserve(static_cast<std::size_t>(16 * meshed_points));
    base_.reserve(static_cast<std::size_t>(3 * meshed_points));
    classify_cells(rep);
    for (int n = 0; n < 3; ++n) {
      meter.check_cancelled();
      meter.report(0.1 + 0.2 * n, "faces");
      emit_faces(n, rep);
    }
    meter.check_cancelled();
    emit_cored_cells(rep);
    meter.check_cancelled();
    meter.report(0.8, "relaxing");
    relax(rep);
  }

  TetMesh finish(const Grid& grid) {
    TetMesh m;
    for (const auto& [v, x] : relaxed_) base_[static_cast<std::size_t>(v)] = x;
    const Eigen::Matrix3d A = grid.voxel_to_world.topLeftCorner<3, 3>();
    const Eigen::Vector3d o = grid.to_world(-1, -1, -1);  // padded index 0
    m.vertices.resize(base_.size());
    for (std::size_t i = 0; i < base_.size(); ++i) m.vertices[i] = A * base_[i] + o;
    std::vector<Eigen::Vector3d>().swap(base_);
    if (grid.voxel_to_world.topLeftCorner<3, 3>().determinant() < 0)
      for (auto& t : tets_) std::swap(t[2], t[3]);
    m.tets = std::move(tets_);
    m.materials = std::move(mats_);
    return m;
  }

 private:
  const DualContourTetParams& prm_;
  std::array<int64_t, 3> P_{}, stride_{};
  std::vector<uint32_t> lab_;
  std::vector<int32_t> gid_, cid_, eid_, fid_;
  std::unordered_map<uint64_t, int32_t> bid_;
  std::vector<uint8_t> cored_;
  std::vector<Eigen::Vector3d> base_;  // positions with every dual vertex centred, padded voxel units
  std::vector<std::pair<int32_t, Eigen::Vector3d>> relaxed_;  // dual vertices moved towards mass centres
  std::vector<std::array<int32_t, 4>> tets_;
  std::vector<uint16_t> mats_;

  int64_t index(int64_t x, int64_t y, int64_t z) const { return x + P_[0] * (y + P_[1] * z); }
  Eigen::Vector3d point(int64_t p) const {
    const int64_t x = p % P_[0], y = (p / P_[0]) % P_[1], z = p / (P_[0] * P_[1]);
    return {static_cast<double>(x), static_cast<double>(y), static_cast<double>(z)};
  }
  bool meshed(uint32_t l) const { return l != kOutside && (l != 0 || prm_.mesh_background); }
  uint32_t lab(int64_t p) const { return lab_[static_cast<std::size_t>(p)]; }
  int64_t corner(int64_t cell, int b) const {
    return cell + ((b & 1) ? stride_[0] : 0) + ((b & 2) ? stride_[1] : 0) + ((b & 4) ? stride_[2] : 0);
  }

  int32_t add_vertex(const Eigen::Vector3d& x) {
    HEWMESH_ASSERT(base_.size() < static_cast<std::size_t>(INT32_MAX), "too many vertices for 32-bit indices");
    base_.push_back(x);
    return static_cast<int32_t>(base_.size() - 1);
  }
  static int32_t& slot(std::vector<int32_t>& v, int64_t i) { return v[static_cast<std::size_t>(i)]; }

  Eigen::Vector3d face_centre(int64_t p, int n) const {
    Eigen::Vector3d x = point(p);
    x[(n + 1) % 3] += 0.5;
    x[(n + 2) % 3] += 0.5;
    return x;
  }
  // Face corners in cyclic order: p, p+u, p+u+v, p+v with u, v the axes after the normal n.
  std::array<int64_t, 4> face_corners(int64_t p, int n) const {
    const int64_t su = stride_[static_cast<std::size_t>((n + 1) % 3)], sv = stride_[static_cast<std::size_t>((n + 2) % 3)];
    return {p, p + su, p + su + sv, p + sv};
  }

  Eigen::Vector3d position(const VRef& r) const {
    switch (r.kind) {
      case VRef::Grid: return point(r.p);
      case VRef::Edge: {
        Eigen::Vector3d x = point(r.p);
        x[r.axis] += 0.5;
        return x;
      }
      case VRef::Face: return face_centre(r.p, r.axis);
      case VRef::Bridge: {
        const Eigen::Vector3d f = face_centre(r.p, r.axis);
        const Eigen::Vector3d q = point(face_corners(r.p, r.axis)[static_cast<std::size_t>(r.slot)]);
        return f + prm_.bridge_fraction * (q - f);
      }
    }
    return {};
  }

  int32_t resolve(const VRef& r) {
    int32_t* s = nullptr;
    switch (r.kind) {
      case VRef::Grid: s = &slot(gid_, r.p); break;
      case VRef::Edge: s = &slot(eid_, 3 * r.p + r.axis); break;
      case VRef::Face: s = &slot(fid_, 3 * r.p + r.axis); break;
      case VRef::Bridge: {
        auto [it, fresh] = bid_.try_emplace(r.key(), -1);
        s = &it->second;
        break;
      }
    }
    if (*s < 0) *s = add_vertex(position(r));
    return *s;
  }

  int32_t cell_vertex(int64_t c) {
    int32_t& s = slot(cid_, c);
    if (s >= 0) return s;
    const Eigen::Vector3d centre = point(c) + Eigen::Vector3d::Constant(0.5);
    s = add_vertex(centre);
    if (prm_.mass_centre_weight > 0 && !cored_[static_cast<std::size_t>(c)]) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      int count = 0;
      for (int b = 0; b < 8; ++b)
        for (int a = 0; a < 3; ++a)
          if (!(b & (1 << a))) {
            const int b2 = b | (1 << a);
            if (lab(corner(c, b)) != lab(corner(c, b2))) {
              sum += point(corner(c, b)) + 0.5 * Eigen::Vector3d::Unit(a);
              ++count;
            }
          }
      if (count > 0) relaxed_.emplace_back(s, centre + prm_.mass_centre_weight * (sum / count - centre));
    }
    return s;
  }

  // Appends tet (a, b, c, d) of label l, oriented positively by the centred geometry.
  void emit(int32_t a, int32_t b, int32_t c, int32_t d, uint32_t l) {
    const auto& X = base_;
    const double v = core::signed_volume(X[static_cast<std::size_t>(a)], X[static_cast<std::size_t>(b)],
                                            X[static_cast<std::size_t>(c)], X[static_cast<std::size_t>(d)]);
    HEWMESH_ASSERT(v != 0, "dual contouring produced a flat tet");
    if (v < 0) std::swap(c, d);
    tets_.push_back({a, b, c, d});
    mats_.push_back(static_cast<uint16_t>(l));
  }

  // Step 1: find the cells that cannot be coned from their centre (a material's part of the cell
  // boundary is not a disk after face bridging).
  void classify_cells(DualContourTetReport& rep) {
    for (int64_t z = 0; z + 1 < P_[2]; ++z)
      for (int64_t y = 0; y + 1 < P_[1]; ++y)
        for (int64_t x = 0; x + 1 < P_[0]; ++x) {
          const int64_t c = index(x, y, z);
          std::array<uint32_t, 8> l;
          bool mixed = false, any = false;
          for (int b = 0; b < 8; ++b) {
            l[static_cast<std::size_t>(b)] = lab(corner(c, b));
            mixed = mixed || l[static_cast<std::size_t>(b)] != l[0];
            any = any || meshed(l[static_cast<std::size_t>(b)]);
          }
          if (mixed && any && needs_core(l)) {
            cored_[static_cast<std::size_t>(c)] = 1;
            rep.cored_cells++;
          }
        }
  }

  // The triangles of a split face with the label of the side they belong to: each corner's quadrant
  // (cut by the edge midpoints and the face centre; an interior edge's two halves are one triangle);
  // on a bridged face the two unbridged corners' quadrants stop at their points g and the bridged label
  // fills the rest around the face centre.
  void face_triangles(int64_t p, int n, std::vector<FaceTri>& out) const {
    out.clear();
    const auto q = face_corners(p, n);
    const std::array<uint32_t, 4> l{lab(q[0]), lab(q[1]), lab(q[2]), lab(q[3])};
    const int d = face_bridge(l);
    const int u = (n + 1) % 3, v = (n + 2) % 3;
    const VRef F{VRef::Face, static_cast<int8_t>(n), 0, p};
    auto grid = [&](int k) { return VRef{VRef::Grid, 0, 0, q[static_cast<std::size_t>(k)]}; };
    for (int k = 0; k < 4; ++k) {
      const int k1 = (k + 1) % 4;
      if (l[static_cast<std::size_t>(k)] == l[static_cast<std::size_t>(k1)]) {
        out.push_back({{grid(k), grid(k1), F}, l[static_cast<std::size_t>(k)], k});
        continue;
      }
      // Edges in cyclic order: q0q1 (axis u at q0), q1q2 (v at q1), q2q3 (u at q3), q3q0 (v at q0).
      static constexpr std::array<int, 4> lower{0, 1, 3, 0};
      const VRef M{VRef::Edge, static_cast<int8_t>(k % 2 == 0 ? u : v), 0, q[static_cast<std::size_t>(lower[static_cast<std::size_t>(k)])]};
      for (int j : {k, k1}) {
        const bool pulled = d >= 0 && (j % 2) != d;
        if (!pulled) {
          out.push_back({{grid(j), M, F}, l[static_cast<std::size_t>(j)], j});
        } else {
          const VRef G{VRef::Bridge, static_cast<int8_t>(n), static_cast<int8_t>(j), p};
          out.push_back({{grid(j), M, G}, l[static_cast<std::size_t>(j)], j});
          out.push_back({{G, M, F}, l[static_cast<std::size_t>(d)], d});
        }
      }
    }
  }

  // Step 2: every grid face (dual edge) emits its share of the diamonds and pyramids of its four edges,
  // coned to the dual vertices of the two cells beside it.
  void emit_faces(int n, DualContourTetReport& rep) {
    std::vector<FaceTri> tris;
    std::array<int64_t, 3> lo{0, 0, 0}, hi{P_[0] - 1, P_[1] - 1, P_[2] - 1};
    lo[static_cast<std::size_t>(n)] = 1;
    hi[static_cast<std::size_t>(n)] = P_[static_cast<std::size_t>(n)] - 2;
    for (int64_t z = lo[2]; z < hi[2] + (n == 2 ? 1 : 0); ++z)
      for (int64_t y = lo[1]; y < hi[1] + (n == 1 ? 1 : 0); ++y)
        for (int64_t x = lo[0]; x < hi[0] + (n == 0 ? 1 : 0); ++x) {
          const int64_t p = index(x, y, z);
          const auto q = face_corners(p, n);
          const std::array<uint32_t, 4> l{lab(q[0]), lab(q[1]), lab(q[2]), lab(q[3])};
          if (!meshed(l[0]) && !meshed(l[1]) && !meshed(l[2]) && !meshed(l[3])) continue;
          const int64_t below = p - stride_[static_cast<std::size_t>(n)], above = p;
          const bool cb = cored_[static_cast<std::size_t>(below)], ca = cored_[static_cast<std::size_t>(above)];
          const int d = face_bridge(l);
          if (d >= 0) rep.bridged_faces++;
          if (d < 0 && !cb && !ca) {
            emit_plain_face(q, l, n, below, above);
            continue;
          }
          face_triangles(p, n, tris);
          for (int side = 0; side < 2; ++side) {
            const int64_t cell = side == 0 ? below : above;
            if (cored_[static_cast<std::size_t>(cell)]) continue;  // step 3
            for (const auto& t : tris)
              if (meshed(t.label))
                emit(cell_vertex(cell), resolve(t.v[0]), resolve(t.v[1]), resolve(t.v[2]), t.label);
          }
        }
  }

  void emit_plain_face(const std::array<int64_t, 4>& q, const std::array<uint32_t, 4>& l, int n, int64_t below,
                       int64_t above) {
    const int u = (n + 1) % 3, v = (n + 2) % 3;
    static constexpr std::array<int, 4> lower{0, 1, 3, 0};
    int32_t cb = -1, ca = -1;
    auto cells = [&] {
      if (cb < 0) cb = cell_vertex(below), ca = cell_vertex(above);
    };
    for (int k = 0; k < 4; ++k) {
      const int k1 = (k + 1) % 4;
      const uint32_t la = l[static_cast<std::size_t>(k)], lb = l[static_cast<std::size_t>(k1)];
      if (la == lb) {
        if (!meshed(la)) continue;
        cells();
        emit(resolve({VRef::Grid, 0, 0, q[static_cast<std::size_t>(k)]}), resolve({VRef::Grid, 0, 0, q[static_cast<std::size_t>(k1)]}), cb, ca, la);
        continue;
      }
      const VRef M{VRef::Edge, static_cast<int8_t>(k % 2 == 0 ? u : v), 0, q[static_cast<std::size_t>(lower[static_cast<std::size_t>(k)])]};
      for (int j : {k, k1}) {
        const uint32_t lj = l[static_cast<std::size_t>(j)];
        if (!meshed(lj)) continue;
        cells();
        emit(resolve({VRef::Grid, 0, 0, q[static_cast<std::size_t>(j)]}), resolve(M), cb, ca, lj);
      }
    }
  }

  // Step 3: cored cells. Each boundary triangle T is extruded to its copy T' scaled by core_radius
  // about the cell centre (a prism of T's label, split by the lower-key diagonal rule so that
  // neighbouring prisms agree); the core label fills the cones from the centre to the T' of the lifted
  // corners (detail::choose_core), the other triangles' cones keep their own labels.
  void emit_cored_cells(DualContourTetReport& rep) {
    std::vector<FaceTri> tris;
    std::vector<std::pair<uint64_t, int32_t>> inner;
    for (int64_t c = 0; c < static_cast<int64_t>(cored_.size()); ++c) {
      if (!cored_[static_cast<std::size_t>(c)]) continue;
      std::array<uint32_t, 8> l;
      for (int b = 0; b < 8; ++b) l[static_cast<std::size_t>(b)] = lab(corner(c, b));
      const detail::CoreLift cl = detail::choose_core(l, [&](uint32_t x) { return meshed(x); });
      rep.lifted_corners += __builtin_popcount(cl.lift);
      const Eigen::Vector3d centre = point(c) + Eigen::Vector3d::Constant(0.5);
      inner.clear();
      auto inner_vertex = [&](const VRef& r) {
        const uint64_t k = r.key();
        for (const auto& [key, id] : inner)
          if (key == k) return id;
        const int32_t id = add_vertex(centre + prm_.core_radius * (position(r) - centre));
        inner.emplace_back(k, id);
        return id;
      };
      for (int n = 0; n < 3; ++n)
        for (int s = 0; s < 2; ++s) {
          face_triangles(c + s * stride_[static_cast<std::size_t>(n)], n, tris);
          for (const auto& t : tris) {
            // A lifted triangle's cone to T' holds the core; any other's keeps the triangle's label, so
            // that its prism and cone are the uncored cell's cone from the centre.
            const uint32_t inside = cl.lifted(detail::face_corner_in_cell(n, s, t.corner)) ? cl.core : t.label;
            if (meshed(t.label)) emit_prism(t, inner_vertex);
            if (meshed(inside))
              emit(cell_vertex(c), inner_vertex(t.v[0]), inner_vertex(t.v[1]), inner_vertex(t.v[2]), inside);
          }
        }
    }
  }

  template <class Inner>
  void emit_prism(const FaceTri& t, Inner& inner_vertex) {
    std::array<VRef, 3> s = t.v;
    std::sort(s.begin(), s.end(), [](const VRef& a, const VRef& b) { return a.key() < b.key(); });
    const int32_t a = resolve(s[0]), b = resolve(s[1]), c = resolve(s[2]);
    const int32_t a1 = inner_vertex(s[0]), b1 = inner_vertex(s[1]), c1 = inner_vertex(s[2]);
    emit(a, b, c, c1, t.label);
    emit(a, b, b1, c1, t.label);
    emit(a, a1, b1, c1, t.label);
  }

  // Step 4 (mass_centre_weight > 0): undo moves that flatten a tet below min_volume_ratio of its
  // centred volume, until none does; with every dual vertex centred all tets are positive.
  void relax(DualContourTetReport& rep) {
    rep.relaxed_cells = static_cast<int64_t>(relaxed_.size());
    if (relaxed_.empty()) return;
    std::vector<Eigen::Vector3d> pos = base_;
    std::vector<uint8_t> moved(base_.size(), 0);
    for (const auto& [v, x] : relaxed_) pos[static_cast<std::size_t>(v)] = x, moved[static_cast<std::size_t>(v)] = 1;
    bool changed = true;
    while (changed) {
      changed = false;
      for (const auto& t : tets_) {
        auto P = [&](int i) -> const Eigen::Vector3d& { return pos[static_cast<std::size_t>(t[static_cast<std::size_t>(i)])]; };
        auto B = [&](int i) -> const Eigen::Vector3d& { return base_[static_cast<std::size_t>(t[static_cast<std::size_t>(i)])]; };
        const double vp = core::signed_volume(P(0), P(1), P(2), P(3));
        const double vb = core::signed_volume(B(0), B(1), B(2), B(3));
        if (vp >= prm_.min_volume_ratio * vb) continue;
        for (int32_t v : t)
          if (moved[static_cast<std::size_t>(v)]) {
            moved[static_cast<std::size_t>(v)] = 0;
            pos[static_cast<std::size_t>(v)] = base_[static_cast<std::size_t>(v)];
            rep.recentred_cells++;
            changed = true;
          }
      }
    }
    std::erase_if(relaxed_, [&](const auto& r) { return !moved[static_cast<std::size_t>(r.first)]; });
  }
};

}  // namespace

namespace detail {

std::vector<int64_t> check_dual_contour_input(const LabelVolume& labels, const DualContourTetParams& params) {
  const Grid& g = labels.grid;
  if (g.dims[0] < 1 || g.dims[1] < 1 || g.dims[2] < 1 || labels.data.size() != static_cast<std::size_t>(g.voxel_count()))
    fail(ErrorKind::InvalidInput, "dual contouring: the label volume is empty or its data does not match its dims");
  uint16_t max_label = 0;
  for (uint16_t l : labels.data) max_label = std::max(max_label, l);
  std::vector<int64_t> count(static_cast<std::size_t>(max_label) + 1, 0);
  for (uint16_t l : labels.data) count[l]++;
  int distinct = 0;
  for (int64_t c : count) distinct += c > 0;
  if (distinct == 1) {
    const uint16_t only = labels.data[0];
    fail(ErrorKind::InvalidInput,
         only == 0 ? std::string("dual contouring: every voxel is background (label 0); nothing to mesh")
                   : "dual contouring: every voxel has label " + std::to_string(only) +
                         "; expected at least two labels (a material and background or another material)");
  }
  if (params.bridge_fraction <= 0 || params.bridge_fraction >= 1 || params.core_radius <= 0 ||
      params.core_radius >= 1 || params.mass_centre_weight < 0 || params.mass_centre_weight > 1)
    fail(ErrorKind::InvalidInput, "dual contouring: bridge_fraction and core_radius must be in (0, 1), "
                                  "mass_centre_weight in [0, 1]");
  return count;
}

void fill_material_stats(const TetMesh& mesh, const Grid& g, const std::vector<int64_t>& count,
                         const DualContourTetParams& params, DualContourTetReport& rep) {
  const double voxel_volume = std::abs(g.voxel_to_world.topLeftCorner<3, 3>().determinant());
  std::vector<MaterialStats> per(count.size());
  const std::vector<double> volumes = core::tet_material_volumes(mesh);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) per[mesh.materials[t]].elements++;
  for (std::size_t m = 0; m < per.size(); ++m) per[m].volume = volumes[m];
  for (std::size_t m = 0; m < per.size(); ++m) {
    if (count[m] == 0 || (m == 0 && !params.mesh_background)) continue;
    per[m].material = static_cast<uint16_t>(m);
    per[m].voxels = count[m];
    per[m].voxel_volume = static_cast<double>(count[m]) * voxel_volume;
    rep.materials.push_back(per[m]);
  }
  rep.vertices = static_cast<int64_t>(mesh.vertices.size());
  rep.tets = static_cast<int64_t>(mesh.tets.size());
}

}  // namespace detail

TetMesh dual_contour_tet(const LabelVolume& labels, const DualContourTetParams& params, DualContourTetReport* report,
                         const Progress& progress) {
  const core::Stopwatch t0;
  core::ProgressMeter meter(progress);
  const auto count = detail::check_dual_contour_input(labels, params);
  DualContourTetReport rep;
  Builder b(labels, params);
  b.run(rep, meter);
  meter.check_cancelled();
  TetMesh mesh = b.finish(labels.grid);
  detail::fill_material_stats(mesh, labels.grid, count, params, rep);
  rep.seconds = t0.seconds();
  meter.report(1, "done");
  if (report) *report = std::move(rep);
  return mesh;
}

}  // namespace hewmesh::mesh
