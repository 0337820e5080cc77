#include <hewmesh/flow/sharpen_features.h>

#include <Eigen/Dense>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace hewmesh::flow {

using Eigen::Vector3d;

namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

struct Plane {
  Vector3d n;      // outward (the side the surface's normals point to)
  double d = 0;    // n · x = d on the plane
  Vector3d centroid = Vector3d::Zero();  // of the samples it was fitted to
  std::vector<int32_t> members;  // the samples (kept for grown neighbourhoods only)
};

// What a vertex is asked to do: move onto the feature (edge or corner), onto its nearest plane, or stay.
struct Target {
  enum Kind : uint8_t { None, Plane, Edge, Corner } kind = None;
  Vector3d feature = Vector3d::Zero(), plane = Vector3d::Zero();  // the two candidate positions
  double fraction = 1;  // of the move to the plane position that is made (demotions shorten it)
};

double mean_edge_length(const std::vector<Vector3d>& x, const SurfaceMesh& m) {
  double sum = 0;
  for (const auto& t : m.triangles)
    for (int e = 0; e < 3; ++e) sum += (x[static_cast<std::size_t>(t[e])] - x[static_cast<std::size_t>(t[(e + 1) % 3])]).norm();
  return m.triangles.empty() ? 1.0 : std::max(sum / (3.0 * double(m.triangles.size())), 1e-300);
}

std::vector<Vector3d> vertex_normals(const std::vector<Vector3d>& x, const SurfaceMesh& m) {
  std::vector<Vector3d> n(x.size(), Vector3d::Zero());
  for (const auto& t : m.triangles) {
    const Vector3d c = (x[static_cast<std::size_t>(t[1])] - x[static_cast<std::size_t>(t[0])])
                           .cross(x[static_cast<std::size_t>(t[2])] - x[static_cast<std::size_t>(t[0])]);
    for (int k = 0; k < 3; ++k) n[static_cast<std::size_t>(t[k])] += c;
  }
  for (Vector3d& v : n) v = v.norm() > 1e-300 ? Vector3d(v.normalized()) : Vector3d::Zero();
  return n;
}

// Per-thread work arrays of the neighbourhood search (seen[v] == stamp: v visited for this vertex).
struct Scratch {
  explicit Scratch(std::size_t nv) : seen(nv, 0) {}
  std::vector<int32_t> nb, samples;
  std::vector<uint32_t> seen;
  uint32_t stamp = 0;
};

// The vertices within Euclidean distance r of vertex i, reached along mesh edges (i included).
void neighbourhood(const std::vector<Vector3d>& x, const SurfaceTopology& t, std::size_t i, double r,
                   std::vector<int32_t>& out, std::vector<uint32_t>& seen, uint32_t stamp) {
  out.clear();
  out.push_back(static_cast<int32_t>(i));
  seen[i] = stamp;
  for (std::size_t head = 0; head < out.size(); ++head) {
    const auto v = static_cast<std::size_t>(out[head]);
    for (int32_t k = t.vv_offset[v]; k < t.vv_offset[v + 1]; ++k) {
      const int32_t j = t.vv_neighbor[static_cast<std::size_t>(k)];
      if (seen[static_cast<std::size_t>(j)] == stamp) continue;
      seen[static_cast<std::size_t>(j)] = stamp;
      if ((x[static_cast<std::size_t>(j)] - x[i]).norm() <= r) out.push_back(j);
    }
  }
}

// Step 1: flat at the scale flat_radius.
std::vector<uint8_t> face_samples(const std::vector<Vector3d>& x, const std::vector<Vector3d>& n, const SurfaceTopology& t,
                                  const std::vector<uint8_t>& movable, const std::vector<uint8_t>& manifold,
                                  double r, double cos_flat) {
  std::vector<uint8_t> flat(x.size(), 0);
  tbb::enumerable_thread_specific<Scratch> scratch([&] { return Scratch(x.size()); });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, x.size(), 2048), [&](const tbb::blocked_range<std::size_t>& range) {
    Scratch& s = scratch.local();
    for (std::size_t i = range.begin(); i < range.end(); ++i) {
      if (!manifold[i] || !movable[i] || n[i].isZero()) continue;
      std::vector<int32_t>& nb = s.nb;
      neighbourhood(x, t, i, r, nb, s.seen, ++s.stamp);
      bool ok = nb.size() > 1;
      for (int32_t j : nb) ok = ok && n[static_cast<std::size_t>(j)].dot(n[i]) >= cos_flat;
      flat[i] = ok;
    }
  });
  return flat;
}

// A bevel: a normal between two larger planes' normals, near the great circle through them (the chamfer
// that the voxel staircase cuts along an edge turned off the grid, flattened by the flow).
bool is_bevel(const std::vector<Plane>& larger, const Vector3d& n) {
  const double sin_off = std::sin(15.0 * kDegree);
  for (std::size_t a = 0; a < larger.size(); ++a)
    for (std::size_t b = a + 1; b < larger.size(); ++b) {
      const Vector3d& na = larger[a].n;
      const Vector3d& nb = larger[b].n;
      const Vector3d axis = na.cross(nb);
      if (axis.norm() < 1e-6) continue;
      const double ab = na.dot(nb);
      if (std::abs(n.dot(axis.normalized())) < sin_off && n.dot(na) > ab && n.dot(nb) > ab) return true;
    }
  return false;
}

// Step 2: planes from the normal clusters of the face samples near a vertex, largest first. grown: the
// neighbourhood is the second, wider look (step 2b): a curved cluster there gives no planes at all, and
// the planes keep their samples (lies_over).
std::vector<Plane> cluster_planes(const std::vector<Vector3d>& x, const std::vector<Vector3d>& n,
                                  const std::vector<int32_t>& samples, const FeatureParams& p, double h, bool grown = false) {
  struct Cluster {
    Vector3d sum = Vector3d::Zero();
    std::vector<int32_t> members;
  };
  std::vector<Cluster> cs;
  const double cos_c = std::cos(p.cluster_angle * kDegree);
  for (int32_t j : samples) {
    const Vector3d& nj = n[static_cast<std::size_t>(j)];
    Cluster* best = nullptr;
    double best_dot = cos_c;
    for (Cluster& c : cs) {
      const double d = c.sum.normalized().dot(nj);
      if (d >= best_dot) best_dot = d, best = &c;
    }
    if (!best) best = &cs.emplace_back();
    best->sum += nj;
    best->members.push_back(j);
  }
  std::stable_sort(cs.begin(), cs.end(), [](const Cluster& a, const Cluster& b) { return a.members.size() > b.members.size(); });
  std::vector<Plane> planes;
  const double cos_min = std::cos(p.min_dihedral * kDegree);
  for (const Cluster& c : cs) {
    if (int(c.members.size()) < p.min_samples) break;
    // The plane through the samples' centroid with the cluster's mean normal. (Not the normal of least
    // positional variance: near an edge or corner a cluster is often a few samples along a strip, whose
    // least-variance direction tilts by 10–15° and puts the plane, and the edge, off the face.)
    Vector3d centroid = Vector3d::Zero();
    for (int32_t j : c.members) centroid += x[static_cast<std::size_t>(j)];
    centroid /= double(c.members.size());
    const Vector3d normal = c.sum.normalized();
    if (grown) {
      // In a grown neighbourhood a cluster whose normals spread beyond flat_angle is a curved face:
      // its planes would make false edges, so the neighbourhood gives none.
      const double cos_flat = std::cos(p.flat_angle * kDegree);
      for (int32_t j : c.members)
        if (n[static_cast<std::size_t>(j)].dot(normal) < cos_flat) return {};
    }
    Plane pl{normal, normal.dot(centroid), centroid, grown ? c.members : std::vector<int32_t>{}};
    double sq = 0;
    for (int32_t j : c.members) sq += std::pow(pl.n.dot(x[static_cast<std::size_t>(j)]) - pl.d, 2);
    if (std::sqrt(sq / double(c.members.size())) > p.plane_tolerance * h) continue;
    bool distinct = true;
    for (const Plane& q : planes) distinct = distinct && std::abs(q.n.dot(pl.n)) <= cos_min;
    if (distinct && !is_bevel(planes, pl.n)) planes.push_back(pl);
  }
  return planes;
}

// Whether the foot of y on the plane is within r of one of the plane's samples.
bool lies_over(const std::vector<Vector3d>& x, const Vector3d& y, const Plane& pl, double r) {
  const Vector3d foot = y - (pl.n.dot(y) - pl.d) * pl.n;
  for (int32_t j : pl.members)
    if ((x[static_cast<std::size_t>(j)] - foot).squaredNorm() <= r * r) return true;
  return false;
}

// The smallest move of x onto the intersection of `planes` (the dual-contouring quadric's
// pseudo-inverse, eigenvalues below 5% of the largest dropped) and the rank that was kept.
std::pair<Vector3d, int> feature_move(const Vector3d& x, const std::vector<const Plane*>& planes) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Vector3d b = Vector3d::Zero();
  for (const Plane* pl : planes) {
    A += pl->n * pl->n.transpose();
    b += pl->n * (pl->d - pl->n.dot(x));
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(A);
  const Vector3d ev = es.eigenvalues();
  Vector3d move = Vector3d::Zero();
  int rank = 0;
  for (int k = 0; k < 3; ++k)
    if (ev(k) > 0.05 * ev(2)) move += es.eigenvectors().col(k) * (es.eigenvectors().col(k).dot(b) / ev(k)), ++rank;
  return {move, rank};
}

// The nearest point of x on the wedge of the two planes nearest x: the solid is the intersection of
// their inner half-spaces where the edge is convex (each plane's samples lie inside the other plane),
// the union where it is concave. The projection onto a plane is the nearest point only when it lands
// on the wedge's face, i.e. inside the other plane (convex; outside for concave); otherwise the edge
// line is: a vertex of the staircase sticking out past a convex edge (or into a concave one) goes onto
// the edge, not onto the extension of a face. Sets tg to an edge move (up to max_move) in that case.
void wedge_target(const Vector3d& x, const std::vector<Plane>& planes, const FeatureParams& p, double h, Target& tg) {
  std::vector<std::pair<double, std::size_t>> by_distance;
  for (std::size_t k = 0; k < planes.size(); ++k) by_distance.push_back({std::abs(planes[k].d - planes[k].n.dot(x)), k});
  std::sort(by_distance.begin(), by_distance.end());
  const Plane& a = planes[by_distance[0].second];
  const Plane& b = planes[by_distance[1].second];
  const double side = (a.n.dot(b.centroid) - a.d) + (b.n.dot(a.centroid) - b.d);
  const double sign = side < 0 ? 1.0 : -1.0;  // convex: +1; concave: the complement is convex
  auto s = [&](const Plane& q, const Vector3d& y) { return sign * (q.n.dot(y) - q.d); };
  const Vector3d pa = x - (a.n.dot(x) - a.d) * a.n, pb = x - (b.n.dot(x) - b.d) * b.n;
  const bool a_valid = s(b, pa) <= 0, b_valid = s(a, pb) <= 0;
  if (a_valid) {
    if (!b_valid || (pa - x).squaredNorm() <= (pb - x).squaredNorm()) tg.plane = pa;
    else tg.plane = pb;
    return;
  }
  if (b_valid) {
    tg.plane = pb;
    return;
  }
  const auto [move, rank] = feature_move(x, {&a, &b});
  if (rank == 2 && move.norm() <= p.max_move * h) tg.feature = x + move, tg.kind = Target::Edge;
}

// Step 3: the feature point and the nearest-plane projection of x. With three or more planes the
// corner when it is within snap, else the nearest edge of two of them within snap (a vertex on an edge
// near a corner sees the corner's three faces but belongs on the edge), else the nearest plane.
Target feature_target(const Vector3d& x, const std::vector<Plane>& planes, const FeatureParams& p, double h) {
  Target tg;
  if (planes.size() < 2) return tg;
  double nearest = 1e300;
  for (const Plane& pl : planes) {
    const double r = pl.d - pl.n.dot(x);
    if (std::abs(r) < nearest) nearest = std::abs(r), tg.plane = x + r * pl.n;
  }
  std::vector<const Plane*> all;
  for (const Plane& pl : planes) all.push_back(&pl);
  const auto [move, rank] = feature_move(x, all);
  double best = p.snap * h;
  if (move.norm() <= best) {
    tg.feature = x + move;
    tg.kind = rank >= 3 ? Target::Corner : Target::Edge;
    return tg;
  }
  if (planes.size() >= 3)
    for (std::size_t a = 0; a < planes.size(); ++a)
      for (std::size_t c = a + 1; c < planes.size(); ++c) {
        const auto [m2, r2] = feature_move(x, {&planes[a], &planes[c]});
        if (r2 == 2 && m2.norm() <= best) best = m2.norm(), tg.feature = x + m2, tg.kind = Target::Edge;
      }
  if (tg.kind == Target::None) wedge_target(x, planes, p, h, tg);
  if (tg.kind == Target::None && (tg.plane - x).norm() <= p.max_move * h) tg.kind = Target::Plane;
  return tg;
}

Vector3d position_of(const Target& t, const Vector3d& x) {
  if (t.kind == Target::Edge || t.kind == Target::Corner) return t.feature;
  return t.kind == Target::Plane ? Vector3d(x + t.fraction * (t.plane - x)) : x;
}

// Step 4: demote the targets of triangles that would collapse or turn over, one vertex per triangle and
// round: the one moving farthest onto an edge or corner goes to its nearest plane, else the one moving
// farthest towards a plane goes half as far (below 1/8 it stays). After the last round every vertex of a
// triangle still bad stays.
std::size_t apply_targets(std::vector<Vector3d>& x, const SurfaceMesh& m, std::vector<Target>& tg) {
  const std::vector<Vector3d> x0 = x;
  std::size_t demoted = 0;
  auto bad = [&](const std::array<int32_t, 3>& t) {
    const auto a = static_cast<std::size_t>(t[0]), b = static_cast<std::size_t>(t[1]), c = static_cast<std::size_t>(t[2]);
    const Vector3d before = (x0[b] - x0[a]).cross(x0[c] - x0[a]), after = (x[b] - x[a]).cross(x[c] - x[a]);
    return after.dot(before) <= 0.05 * before.squaredNorm();
  };
  constexpr int kRounds = 10;
  for (int round = 0; round <= kRounds; ++round) {
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = position_of(tg[i], x0[i]);
    std::size_t count = 0;
    for (const auto& t : m.triangles) {
      if (!bad(t)) continue;
      ++count;
      if (round == kRounds) {
        for (int32_t v : t) tg[static_cast<std::size_t>(v)].kind = Target::None;
        continue;
      }
      std::size_t pick = x.size();
      double far = -1;
      for (bool feature : {true, false}) {
        for (int32_t v : t) {
          const auto i = static_cast<std::size_t>(v);
          const bool on_feature = tg[i].kind == Target::Edge || tg[i].kind == Target::Corner;
          if (on_feature != feature || tg[i].kind == Target::None) continue;
          const double d = (x[i] - x0[i]).norm();
          if (d > far) far = d, pick = i;
        }
        if (pick < x.size()) break;
      }
      if (pick == x.size()) continue;
      Target& q = tg[pick];
      if (q.kind != Target::Plane) q.kind = Target::Plane;
      else if ((q.fraction *= 0.5) < 0.125) q.kind = Target::None;
      ++demoted;
    }
    if (count == 0) break;
    if (round == kRounds)
      for (std::size_t i = 0; i < x.size(); ++i) x[i] = position_of(tg[i], x0[i]);
  }
  return demoted;
}

}  // namespace

std::vector<uint8_t> feature_movable(const SurfaceMesh& m, const SurfaceTopology& t) {
  std::vector<uint8_t> movable(t.free.begin(), t.free.end());
  // A pinch: not free, one {inside, outside} pair on all its triangles, every edge at it shared by an
  // even number (≥ 2) of them.
  std::vector<int32_t> count;
  for (std::size_t i = 0; i < movable.size(); ++i) {
    if (movable[i] || t.vf_offset[i] == t.vf_offset[i + 1]) continue;
    bool ok = true;
    const auto pair0 = m.materials[static_cast<std::size_t>(t.vf_corner[static_cast<std::size_t>(t.vf_offset[i])] / 3)];
    const int32_t n0 = t.vv_offset[i], n1 = t.vv_offset[i + 1];
    count.assign(static_cast<std::size_t>(n1 - n0), 0);
    for (int32_t k = t.vf_offset[i]; k < t.vf_offset[i + 1] && ok; ++k) {
      const int32_t fc = t.vf_corner[static_cast<std::size_t>(k)];
      const auto f = static_cast<std::size_t>(fc / 3);
      ok = m.materials[f] == pair0;
      for (int e : {1, 2}) {
        const int32_t j = m.triangles[f][static_cast<std::size_t>((fc % 3 + e) % 3)];
        const auto it = std::lower_bound(t.vv_neighbor.begin() + n0, t.vv_neighbor.begin() + n1, j);
        ++count[static_cast<std::size_t>(it - (t.vv_neighbor.begin() + n0))];
      }
    }
    for (int32_t c : count) ok = ok && c >= 2 && c % 2 == 0;
    movable[i] = ok;
  }
  return movable;
}

FeatureReport sharpen_features(std::vector<Vector3d>& x, const SurfaceMesh& m, const SurfaceTopology& t,
                               const FeatureParams& p, std::vector<uint8_t>* kinds) {
  FeatureReport r;
  if (!p.enabled || x.empty() || m.triangles.empty()) return r;
  const double h = mean_edge_length(x, m);
  const std::vector<uint8_t> movable = feature_movable(m, t);
  const std::vector<Vector3d> n = vertex_normals(x, m);
  const std::vector<uint8_t> flat =
      face_samples(x, n, t, movable, t.free, p.flat_radius * h, std::cos(p.flat_angle * kDegree));
  std::vector<Target> tg(x.size());
  tbb::enumerable_thread_specific<Scratch> scratch([&] { return Scratch(x.size()); });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, x.size(), 1024), [&](const tbb::blocked_range<std::size_t>& range) {
    Scratch& s = scratch.local();
    for (std::size_t i = range.begin(); i < range.end(); ++i) {
      if (!movable[i]) continue;
      // A vertex off the faces whose neighbourhood gives fewer than two planes (too few flat samples
      // near a corner or beside a face's leftover steps) looks once more, twice as far; there only
      // planes over which it lies count (its foot within `radius` of one of their samples).
      std::vector<int32_t>& samples = s.samples;
      for (int attempt = 0; attempt < 2; ++attempt) {
        const bool grown = attempt == 1;
        neighbourhood(x, t, i, (grown ? 2 : 1) * p.radius * h, s.nb, s.seen, ++s.stamp);
        samples.clear();
        for (int32_t j : s.nb)
          if (flat[static_cast<std::size_t>(j)]) samples.push_back(j);
        std::vector<Plane> planes = cluster_planes(x, n, samples, p, h, grown);
        if (grown) std::erase_if(planes, [&](const Plane& pl) { return !lies_over(x, x[i], pl, p.radius * h); });
        tg[i] = feature_target(x[i], planes, p, h);
        if (planes.size() >= 2 || flat[i]) break;
      }
    }
  });
  // A pinch that no plane fit reaches goes to the centroid of its neighbours (the flow left it behind).
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (t.free[i] || !movable[i] || tg[i].kind != Target::None) continue;
    Vector3d c = Vector3d::Zero();
    for (int32_t k = t.vv_offset[i]; k < t.vv_offset[i + 1]; ++k) c += x[static_cast<std::size_t>(t.vv_neighbor[static_cast<std::size_t>(k)])];
    tg[i].plane = c / double(t.vv_offset[i + 1] - t.vv_offset[i]);
    tg[i].kind = Target::Plane;
  }
  r.demoted = apply_targets(x, m, tg);
  if (kinds) {
    kinds->resize(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) (*kinds)[i] = tg[i].kind;
  }
  for (std::size_t i = 0; i < x.size(); ++i) {
    r.face_samples += flat[i];
    if (tg[i].kind == Target::None) continue;
    r.edge_vertices += tg[i].kind == Target::Edge;
    r.corner_vertices += tg[i].kind == Target::Corner;
    r.plane_vertices += tg[i].kind == Target::Plane;
    r.pinch_vertices += !t.free[i];
  }
  return r;
}

}  // namespace hewmesh::flow
