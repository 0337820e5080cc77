#include <hewmesh/core/surface_intersections.h>

#include <hewmesh/core/face_matching.h>
#include <hewmesh/core/stopwatch.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

namespace hewmesh::core {

using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

using Tri = std::array<Vector3d, 3>;

// Orientations within a relative 1e-12 of zero (an angle of 1e-12 rad) are zero: coordinates such as
// 22.975 are not exact in binary, so the faces of a flat stretch of a dual-contouring surface are
// coplanar only up to rounding (about 1e-16 relative), and an exact test would see them cross.
constexpr double kFlat = 1e-12;
constexpr double kCoplanar = 1e-9;
double orient2d(const Vector2d& a, const Vector2d& b, const Vector2d& c) {
  const Vector2d u = b - a, v = c - a;
  const double o = u.x() * v.y() - u.y() * v.x();
  return std::abs(o) <= kFlat * u.norm() * v.norm() ? 0.0 : o;
}
double orient3d(const Vector3d& a, const Vector3d& b, const Vector3d& c, const Vector3d& d) {
  const Vector3d u = b - a, n = (c - a).cross(d - a);
  const double o = u.dot(n);
  return std::abs(o) <= kFlat * u.norm() * n.norm() ? 0.0 : o;
}
// Side of point d w.r.t. the plane through o with normal n, zero within the same relative tolerance.
double plane_side(const Vector3d& n, const Vector3d& o, const Vector3d& d) {
  const Vector3d u = d - o;
  const double s = n.dot(u);
  return s * s <= kFlat * kFlat * n.squaredNorm() * u.squaredNorm() ? 0.0 : s;
}
int sign(double x) { return (x > 0) - (x < 0); }

// Drops the coordinate along which the plane normal n is largest: a projection that keeps the plane's
// triangles non-degenerate.
struct Projection {
  int u = 0, v = 1;
  explicit Projection(const Vector3d& n) {
    int k = 0;
    n.cwiseAbs().maxCoeff(&k);
    u = (k + 1) % 3, v = (k + 2) % 3;
  }
  Vector2d operator()(const Vector3d& p) const { return {p[u], p[v]}; }
};

// Closed tests in the plane.
bool on_segment(const Vector2d& a, const Vector2d& b, const Vector2d& p) {
  return std::min(a.x(), b.x()) <= p.x() && p.x() <= std::max(a.x(), b.x()) && std::min(a.y(), b.y()) <= p.y() &&
         p.y() <= std::max(a.y(), b.y());
}
bool segments_meet(const Vector2d& a, const Vector2d& b, const Vector2d& c, const Vector2d& d) {
  const int o1 = sign(orient2d(a, b, c)), o2 = sign(orient2d(a, b, d)), o3 = sign(orient2d(c, d, a)), o4 = sign(orient2d(c, d, b));
  if (o1 * o2 < 0 && o3 * o4 < 0) return true;
  return (o1 == 0 && on_segment(a, b, c)) || (o2 == 0 && on_segment(a, b, d)) || (o3 == 0 && on_segment(c, d, a)) ||
         (o4 == 0 && on_segment(c, d, b));
}
bool point_in_triangle(const Vector2d& p, const std::array<Vector2d, 3>& t) {
  const int s0 = sign(orient2d(t[0], t[1], p)), s1 = sign(orient2d(t[1], t[2], p)), s2 = sign(orient2d(t[2], t[0], p));
  return (s0 >= 0 && s1 >= 0 && s2 >= 0) || (s0 <= 0 && s1 <= 0 && s2 <= 0);
}
bool segment_meets_triangle_2d(const Vector2d& a, const Vector2d& b, const std::array<Vector2d, 3>& t) {
  if (point_in_triangle(a, t) || point_in_triangle(b, t)) return true;
  for (int k = 0; k < 3; ++k)
    if (segments_meet(a, b, t[static_cast<std::size_t>(k)], t[static_cast<std::size_t>((k + 1) % 3)])) return true;
  return false;
}
// Point strictly inside the wedge at the origin spanned by d1, d2 (angle below π).
bool strictly_inside_wedge(const Vector2d& d1, const Vector2d& d2, const Vector2d& e) {
  const Vector2d o(0, 0);
  const int s = sign(orient2d(o, d1, d2));
  return s != 0 && sign(orient2d(o, d1, e)) == s && sign(orient2d(o, e, d2)) == s;
}
bool same_ray(const Vector2d& a, const Vector2d& b) { return orient2d(Vector2d(0, 0), a, b) == 0 && a.dot(b) > 0; }

// Closed segment pq against the closed triangle t (sp, sq: the orientations of p, q w.r.t. t's plane).
bool segment_meets_triangle(const Vector3d& p, const Vector3d& q, double sp, double sq, const Tri& t) {
  if (sign(sp) * sign(sq) > 0) return false;
  if (sp == 0 && sq == 0) {  // the segment lies in the triangle's plane
    const Projection pr((t[1] - t[0]).cross(t[2] - t[0]));
    return segment_meets_triangle_2d(pr(p), pr(q), {pr(t[0]), pr(t[1]), pr(t[2])});
  }
  const int o0 = sign(orient3d(p, q, t[0], t[1])), o1 = sign(orient3d(p, q, t[1], t[2])), o2 = sign(orient3d(p, q, t[2], t[0]));
  return (o0 >= 0 && o1 >= 0 && o2 >= 0) || (o0 <= 0 && o1 <= 0 && o2 <= 0);
}

// Two coplanar triangles with no shared vertex: any contact.
bool coplanar_meet(const Tri& p, const Tri& q) {
  const Projection pr((p[1] - p[0]).cross(p[2] - p[0]));
  const std::array<Vector2d, 3> a{pr(p[0]), pr(p[1]), pr(p[2])}, b{pr(q[0]), pr(q[1]), pr(q[2])};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (segments_meet(a[static_cast<std::size_t>(i)], a[static_cast<std::size_t>((i + 1) % 3)], b[static_cast<std::size_t>(j)],
                        b[static_cast<std::size_t>((j + 1) % 3)]))
        return true;
  return point_in_triangle(a[0], b) || point_in_triangle(b[0], a);
}

}  // namespace

bool triangles_intersect(const Tri& p, const std::array<int32_t, 3>& pi, const Tri& q, const std::array<int32_t, 3>& qi) {
  // Which corners are shared: at[k] = the corner of q equal to p's corner k, or −1.
  std::array<int, 3> at{-1, -1, -1};
  int shared = 0;
  for (int k = 0; k < 3; ++k)
    for (int l = 0; l < 3; ++l)
      if (pi[static_cast<std::size_t>(k)] == qi[static_cast<std::size_t>(l)]) at[static_cast<std::size_t>(k)] = l, ++shared;
  if (shared == 3) return false;  // the same face
  const Vector3d np = (p[1] - p[0]).cross(p[2] - p[0]), nq = (q[1] - q[0]).cross(q[2] - q[0]);
  if (np.squaredNorm() == 0 || nq.squaredNorm() == 0) return false;  // a degenerate face (reported by other checks)
  // Orientations of q's corners w.r.t. p's plane and vice versa; a shared corner is exactly on both.
  std::array<double, 3> sq{}, sp{};
  std::array<bool, 3> q_shared{false, false, false};
  for (int k = 0; k < 3; ++k)
    if (at[static_cast<std::size_t>(k)] >= 0) q_shared[static_cast<std::size_t>(at[static_cast<std::size_t>(k)])] = true;
  // Quick separation (most candidate pairs are neighbours on a smooth surface): the corners of one that
  // are not shared all strictly on one side of the other's plane meet it in the shared corners alone.
  auto one_side = [](const std::array<double, 3>& s, const std::array<bool, 3>& skip) {
    int pos = 0, neg = 0, n = 0;
    for (int k = 0; k < 3; ++k)
      if (!skip[static_cast<std::size_t>(k)]) ++n, pos += s[static_cast<std::size_t>(k)] > 0, neg += s[static_cast<std::size_t>(k)] < 0;
    return pos == n || neg == n;
  };
  for (int l = 0; l < 3; ++l) sq[static_cast<std::size_t>(l)] = q_shared[static_cast<std::size_t>(l)] ? 0.0 : plane_side(np, p[0], q[static_cast<std::size_t>(l)]);
  if (one_side(sq, q_shared)) return false;
  const std::array<bool, 3> p_shared{at[0] >= 0, at[1] >= 0, at[2] >= 0};
  for (int k = 0; k < 3; ++k) sp[static_cast<std::size_t>(k)] = p_shared[static_cast<std::size_t>(k)] ? 0.0 : plane_side(nq, q[0], p[static_cast<std::size_t>(k)]);
  if (one_side(sp, p_shared)) return false;
  // Coplanar: every corner of each within a relative 1e-9 (an angle of 1e-9 rad) of the other's plane,
  // both ways; the 2D tests then decide. A flat stretch of smoothed surface (a mesh clipped by a plane)
  // is coplanar only to about 1e-12, where the 3D tests would meet the planes' ill-defined common line.
  auto near_plane = [](const Vector3d& n, const Vector3d& o, const Vector3d& d) {
    const double s = n.dot(d - o);
    return s * s <= kCoplanar * kCoplanar * n.squaredNorm() * (d - o).squaredNorm();
  };
  bool coplanar = true;
  for (int l = 0; l < 3 && coplanar; ++l)
    coplanar = q_shared[static_cast<std::size_t>(l)] || near_plane(np, p[0], q[static_cast<std::size_t>(l)]);
  for (int k = 0; k < 3 && coplanar; ++k)
    coplanar = at[static_cast<std::size_t>(k)] >= 0 || near_plane(nq, q[0], p[static_cast<std::size_t>(k)]);
  if (shared == 2) {
    if (!coplanar) return false;  // the planes meet in the shared edge's line
    // Coplanar: they fold onto each other when the opposite corners are on the same side of the edge.
    int kp = 0, lq = 0;
    while (at[static_cast<std::size_t>(kp)] >= 0) ++kp;
    while (q_shared[static_cast<std::size_t>(lq)]) ++lq;
    const auto& u = p[static_cast<std::size_t>((kp + 1) % 3)];
    const auto& w = p[static_cast<std::size_t>((kp + 2) % 3)];
    const Projection pr(np);
    return sign(orient2d(pr(u), pr(w), pr(p[static_cast<std::size_t>(kp)]))) *
               sign(orient2d(pr(u), pr(w), pr(q[static_cast<std::size_t>(lq)]))) > 0;
  }
  if (shared == 1) {
    int kv = 0;
    while (at[static_cast<std::size_t>(kv)] < 0) ++kv;
    const int lv = at[static_cast<std::size_t>(kv)];
    const auto& a1 = p[static_cast<std::size_t>((kv + 1) % 3)];
    const auto& a2 = p[static_cast<std::size_t>((kv + 2) % 3)];
    const auto& b1 = q[static_cast<std::size_t>((lv + 1) % 3)];
    const auto& b2 = q[static_cast<std::size_t>((lv + 2) % 3)];
    if (coplanar) {  // their wedges at the shared corner overlap
      const Projection pr(np);
      const Vector2d v = pr(p[static_cast<std::size_t>(kv)]);
      const Vector2d d1 = pr(a1) - v, d2 = pr(a2) - v, e1 = pr(b1) - v, e2 = pr(b2) - v;
      return strictly_inside_wedge(d1, d2, e1) || strictly_inside_wedge(d1, d2, e2) || strictly_inside_wedge(e1, e2, d1) ||
             strictly_inside_wedge(e1, e2, d2) || (same_ray(d1, e1) && same_ray(d2, e2)) || (same_ray(d1, e2) && same_ray(d2, e1));
    }
    // Otherwise both meet the planes' common line in segments from the shared corner; they overlap
    // beyond it iff the edge opposite the corner of one meets the other triangle.
    return segment_meets_triangle(a1, a2, sp[static_cast<std::size_t>((kv + 1) % 3)], sp[static_cast<std::size_t>((kv + 2) % 3)], q) ||
           segment_meets_triangle(b1, b2, sq[static_cast<std::size_t>((lv + 1) % 3)], sq[static_cast<std::size_t>((lv + 2) % 3)], p);
  }
  // No shared corner.
  if (coplanar) return coplanar_meet(p, q);
  auto all_one_side = [](const std::array<double, 3>& s) {
    return (s[0] > 0 && s[1] > 0 && s[2] > 0) || (s[0] < 0 && s[1] < 0 && s[2] < 0);
  };
  if (all_one_side(sq) || all_one_side(sp)) return false;
  for (int k = 0; k < 3; ++k) {
    const auto k1 = static_cast<std::size_t>(k), k2 = static_cast<std::size_t>((k + 1) % 3);
    if (segment_meets_triangle(p[k1], p[k2], sp[k1], sp[k2], q)) return true;
    if (segment_meets_triangle(q[k1], q[k2], sq[k1], sq[k2], p)) return true;
  }
  return false;
}

namespace {

// A dense grid of cells over the faces' bounding boxes, in CSR form (cell → faces whose box touches it).
struct FaceGrid {
  Vector3d origin;
  double cell = 1;
  std::array<int64_t, 3> dim{1, 1, 1};
  std::vector<int64_t> offset;
  std::vector<int32_t> face;
  std::array<int64_t, 3> index(const Vector3d& x) const {
    std::array<int64_t, 3> c;
    for (int k = 0; k < 3; ++k)
      c[static_cast<std::size_t>(k)] =
          std::clamp<int64_t>(static_cast<int64_t>(std::floor((x[k] - origin[k]) / cell)), 0, dim[static_cast<std::size_t>(k)] - 1);
    return c;
  }
  int64_t linear(const std::array<int64_t, 3>& c) const { return (c[2] * dim[1] + c[1]) * dim[0] + c[0]; }
};

template <class Visit>
void for_cells(const FaceGrid& g, const Vector3d& lo, const Vector3d& hi, Visit&& visit) {
  const auto a = g.index(lo), b = g.index(hi);
  for (int64_t z = a[2]; z <= b[2]; ++z)
    for (int64_t y = a[1]; y <= b[1]; ++y)
      for (int64_t x = a[0]; x <= b[0]; ++x) visit(g.linear({x, y, z}));
}

}  // namespace

SurfaceIntersectionReport find_surface_intersections(const std::vector<Vector3d>& x, const std::vector<std::array<int32_t, 3>>& tris,
                                                     const std::vector<uint8_t>* active, const SurfaceIntersectionParams& p) {
  const core::Stopwatch t0;
  SurfaceIntersectionReport r;
  const std::size_t nf = tris.size();
  r.faces = static_cast<int64_t>(nf);
  auto is_active = [&](std::size_t f) { return !active || (*active)[f]; };
  bool any_active = false;
  for (std::size_t f = 0; f < nf && !any_active; ++f) any_active = is_active(f);
  if (nf < 2 || !any_active) return r;
  std::vector<Vector3d> lo(nf), hi(nf);
  Vector3d glo = Vector3d::Constant(1e300), ghi = Vector3d::Constant(-1e300);
  double extent = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    const auto& t = tris[f];
    const Vector3d &a = x[static_cast<std::size_t>(t[0])], &b = x[static_cast<std::size_t>(t[1])], &c = x[static_cast<std::size_t>(t[2])];
    lo[f] = a.cwiseMin(b).cwiseMin(c), hi[f] = a.cwiseMax(b).cwiseMax(c);
    glo = glo.cwiseMin(lo[f]), ghi = ghi.cwiseMax(hi[f]);
    extent += (hi[f] - lo[f]).maxCoeff();
  }
  FaceGrid g;
  g.origin = glo;
  g.cell = p.cell_size > 0 ? p.cell_size : std::max(2.0 * extent / double(nf), 1e-12);
  for (;;) {  // at most 2^24 cells
    for (int k = 0; k < 3; ++k) g.dim[static_cast<std::size_t>(k)] = std::max<int64_t>(1, static_cast<int64_t>(std::floor((ghi[k] - glo[k]) / g.cell)) + 1);
    if (g.dim[0] * g.dim[1] * g.dim[2] <= (int64_t(1) << 24)) break;
    g.cell *= 1.5;
  }
  const int64_t ncell = g.dim[0] * g.dim[1] * g.dim[2];
  // With an active set, only cells touched by an active face matter.
  std::vector<uint8_t> wanted;
  if (active) {
    wanted.assign(static_cast<std::size_t>(ncell), 0);
    for (std::size_t f = 0; f < nf; ++f)
      if (is_active(f)) for_cells(g, lo[f], hi[f], [&](int64_t c) { wanted[static_cast<std::size_t>(c)] = 1; });
  }
  auto keep = [&](int64_t c) { return !active || wanted[static_cast<std::size_t>(c)]; };
  g.offset.assign(static_cast<std::size_t>(ncell) + 1, 0);
  for (std::size_t f = 0; f < nf; ++f)
    for_cells(g, lo[f], hi[f], [&](int64_t c) {
      if (keep(c)) ++g.offset[static_cast<std::size_t>(c) + 1];
    });
  for (int64_t c = 0; c < ncell; ++c) g.offset[static_cast<std::size_t>(c) + 1] += g.offset[static_cast<std::size_t>(c)];
  g.face.resize(static_cast<std::size_t>(g.offset.back()));
  {
    std::vector<int64_t> fill(g.offset.begin(), g.offset.end() - 1);
    for (std::size_t f = 0; f < nf; ++f)
      for_cells(g, lo[f], hi[f], [&](int64_t c) {
        if (keep(c)) g.face[static_cast<std::size_t>(fill[static_cast<std::size_t>(c)]++)] = static_cast<int32_t>(f);
      });
  }
  // Each candidate pair is tested in the one cell that holds the low corner of the boxes' overlap. A
  // cell's faces are swept in order of their boxes' low x, so only boxes overlapping in x are visited.
  tbb::combinable<std::vector<SurfaceFacePair>> found;
  tbb::combinable<int64_t> candidates([] { return int64_t(0); });
  tbb::parallel_for(tbb::blocked_range<int64_t>(0, ncell, 64), [&](const tbb::blocked_range<int64_t>& range) {
    auto& out = found.local();
    int64_t& cand = candidates.local();
    for (int64_t c = range.begin(); c < range.end(); ++c) {
      const int64_t b = g.offset[static_cast<std::size_t>(c)], e = g.offset[static_cast<std::size_t>(c) + 1];
      if (e - b < 2) continue;
      std::sort(g.face.begin() + b, g.face.begin() + e,
                [&](int32_t u, int32_t w) { return lo[static_cast<std::size_t>(u)].x() < lo[static_cast<std::size_t>(w)].x(); });
      for (int64_t i = b; i < e; ++i) {
        const auto f = static_cast<std::size_t>(g.face[static_cast<std::size_t>(i)]);
        const bool f_active = is_active(f);
        for (int64_t j = i + 1; j < e; ++j) {
          const auto h = static_cast<std::size_t>(g.face[static_cast<std::size_t>(j)]);
          if (lo[h].x() > hi[f].x()) break;
          if (!f_active && !is_active(h)) continue;
          if (lo[f].y() > hi[h].y() || lo[h].y() > hi[f].y() || lo[f].z() > hi[h].z() || lo[h].z() > hi[f].z()) continue;
          if (g.linear(g.index(lo[f].cwiseMax(lo[h]))) != c) continue;
          ++cand;
          const auto& tf = tris[f];
          const auto& th = tris[h];
          const Tri pf{x[static_cast<std::size_t>(tf[0])], x[static_cast<std::size_t>(tf[1])], x[static_cast<std::size_t>(tf[2])]};
          const Tri ph{x[static_cast<std::size_t>(th[0])], x[static_cast<std::size_t>(th[1])], x[static_cast<std::size_t>(th[2])]};
          if (!triangles_intersect(pf, tf, ph, th)) continue;
          SurfaceFacePair pr;
          pr.a = static_cast<int32_t>(std::min(f, h)), pr.b = static_cast<int32_t>(std::max(f, h));
          pr.location = (pf[0] + pf[1] + pf[2] + ph[0] + ph[1] + ph[2]) / 6.0;
          out.push_back(pr);
        }
      }
    }
  });
  found.combine_each([&](const std::vector<SurfaceFacePair>& v) { r.pairs.insert(r.pairs.end(), v.begin(), v.end()); });
  r.candidate_pairs = candidates.combine([](int64_t a, int64_t b) { return a + b; });
  std::sort(r.pairs.begin(), r.pairs.end(), [](const auto& a, const auto& b) { return a.a != b.a ? a.a < b.a : a.b < b.b; });
  r.seconds = t0.seconds();
  return r;
}

std::vector<std::array<int32_t, 3>> tet_surface_faces(const TetMesh& m, std::vector<uint8_t>* kind) {
  std::vector<std::array<int32_t, 3>> out;
  if (kind) kind->clear();
  auto face_of = [&](int64_t id) {
    const auto t = static_cast<std::size_t>(id / 4);
    const auto& lf = kTetFaces[static_cast<std::size_t>(id % 4)];
    return std::array<int32_t, 3>{m.tets[t][static_cast<std::size_t>(lf[0])], m.tets[t][static_cast<std::size_t>(lf[1])],
                                  m.tets[t][static_cast<std::size_t>(lf[2])]};
  };
  core::match_faces<3>(m.vertices.size(), m.tets, kTetFaces, [&](int64_t first, int64_t second) {
    const bool boundary = second < 0;
    if (!boundary && m.materials[static_cast<std::size_t>(first / 4)] == m.materials[static_cast<std::size_t>(second / 4)]) return;
    out.push_back(face_of(first));
    if (kind) kind->push_back(boundary ? 0 : 1);
  });
  return out;
}

TetSurfaceIntersectionReport find_tet_surface_intersections(const TetMesh& m, const SurfaceIntersectionParams& p) {
  const core::Stopwatch t0;
  TetSurfaceIntersectionReport r;
  std::vector<uint8_t> kind;
  r.faces = tet_surface_faces(m, &kind);
  r.faces_seconds = t0.seconds();
  r.search = find_surface_intersections(m.vertices, r.faces, nullptr, p);
  for (const auto& pr : r.search.pairs) {
    const int k = kind[static_cast<std::size_t>(pr.a)] + kind[static_cast<std::size_t>(pr.b)];
    ++(k == 0 ? r.boundary_boundary : k == 1 ? r.interface_boundary : r.interface_interface);
  }
  return r;
}

}  // namespace hewmesh::core
