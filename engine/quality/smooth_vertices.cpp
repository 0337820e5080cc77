#include <hewmesh/quality/smooth_vertices.h>
#include <hewmesh/quality/surface_deviation.h>

#include <Eigen/Geometry>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <array>
#include <algorithm>
#include <cmath>
#include <limits>

namespace hewmesh::quality {
namespace {

// Even permutations of a tet that bring local vertex i first (orientation kept).
constexpr int kEven[4][4] = {{0, 1, 2, 3}, {1, 0, 3, 2}, {2, 3, 0, 1}, {3, 2, 1, 0}};

double mean_edge_length(const TetConnectivity& mesh, int32_t v) {
  double sum = 0;
  int n = 0;
  const Eigen::Vector3d& x = mesh.vertices[static_cast<std::size_t>(v)];
  for (int32_t t : mesh.tets_of(v))
    for (int32_t w : mesh.tets[static_cast<std::size_t>(t)])
      if (w != v) {
        sum += (mesh.vertices[static_cast<std::size_t>(w)] - x).norm();
        ++n;
      }
  return n ? sum / n : 0;
}

// x^p, with the common integer exponents done by multiplication.
double power(double x, double p) {
  if (p == 2) return x * x;
  if (p == 1) return x;
  if (p == 3) return x * x * x;
  if (p == 4) return (x * x) * (x * x);
  return std::pow(x, p);
}

// Volume change per material of moving v to x, as (material, ΔV) for the materials around v.
std::vector<std::pair<uint16_t, double>> volume_changes(const TetConnectivity& mesh, int32_t v, const Eigen::Vector3d& x) {
  std::vector<std::pair<uint16_t, double>> out;
  for (int32_t t : mesh.tets_of(v)) {
    const auto& k = mesh.tets[static_cast<std::size_t>(t)];
    const auto P = [&](int i) -> const Eigen::Vector3d& {
      const int32_t w = k[static_cast<std::size_t>(i)];
      return w == v ? x : mesh.vertices[static_cast<std::size_t>(w)];
    };
    const auto O = [&](int i) -> const Eigen::Vector3d& { return mesh.vertices[static_cast<std::size_t>(k[static_cast<std::size_t>(i)])]; };
    const double dv = (P(1) - P(0)).dot((P(2) - P(0)).cross(P(3) - P(0))) / 6.0 -
                      (O(1) - O(0)).dot((O(2) - O(0)).cross(O(3) - O(0))) / 6.0;
    const uint16_t m = mesh.materials[static_cast<std::size_t>(t)];
    auto it = std::find_if(out.begin(), out.end(), [m](const auto& e) { return e.first == m; });
    if (it == out.end()) out.push_back({m, dv});
    else it->second += dv;
  }
  return out;
}

bool within_budget(const VolumeBudget& b, const std::vector<std::pair<uint16_t, double>>& dv) {
  for (const auto& [m, d] : dv) {
    const double now = b.change[m], next = now + d;
    if (std::abs(next) > b.fraction * b.reference[m] && std::abs(next) > std::abs(now)) return false;
  }
  return true;
}


// Joe–Liu quality of every tet around v with v at x, and its gradient with respect to x (false if a tet
// would be inverted or flat).
bool qualities_and_gradients(const TetConnectivity& mesh, int32_t v, const Eigen::Vector3d& x,
                             std::vector<std::pair<double, Eigen::Vector3d>>& out) {
  static const double k = 8.0 * std::pow(3.0, 2.5);
  out.clear();
  for (int32_t t : mesh.tets_of(v)) {
    const auto& tet = mesh.tets[static_cast<std::size_t>(t)];
    int li = 0;
    while (tet[static_cast<std::size_t>(li)] != v) ++li;
    const auto* perm = kEven[li];
    const Eigen::Vector3d& b = mesh.vertices[static_cast<std::size_t>(tet[static_cast<std::size_t>(perm[1])])];
    const Eigen::Vector3d& c = mesh.vertices[static_cast<std::size_t>(tet[static_cast<std::size_t>(perm[2])])];
    const Eigen::Vector3d& d = mesh.vertices[static_cast<std::size_t>(tet[static_cast<std::size_t>(perm[3])])];
    const Eigen::Vector3d xb = b - x, xc = c - x, xd = d - x;
    const double vol = xb.dot(xc.cross(xd)) / 6.0;
    const double s = xb.squaredNorm() + xc.squaredNorm() + xd.squaredNorm() + (c - b).squaredNorm() +
                     (d - b).squaredNorm() + (d - c).squaredNorm();
    if (!(vol > 0) || !(s > 0)) return false;
    const double s15 = s * std::sqrt(s);
    const Eigen::Vector3d dV = -(c - b).cross(d - b) / 6.0;
    const Eigen::Vector3d dS = -2.0 * (xb + xc + xd);
    out.push_back({k * vol / s15, k * (dV / s15 - 1.5 * vol / (s15 * s) * dS)});
  }
  return true;
}

double min_quality_at(const TetConnectivity& mesh, int32_t v, const Eigen::Vector3d& x) {
  double q = 0;
  smoothing_energy(mesh, v, x, 1.0, 1.0, nullptr, &q);
  return q;
}

// The point of least norm in the convex hull of the vectors g (at most a few): the steepest ascent
// direction of min_i g_i·d (Freitag & Ollivier-Gooch's non-smooth max-min direction). Zero when the
// origin is in the hull (x is a local max-min point).
Eigen::Vector3d min_norm_in_hull(const std::vector<Eigen::Vector3d>& g) {
  const auto optimal = [&](const Eigen::Vector3d& p) {
    const double p2 = p.squaredNorm();
    for (const auto& gj : g)
      if (gj.dot(p) < p2 - 1e-12 * (1 + p2)) return false;
    return true;
  };
  Eigen::Vector3d best = Eigen::Vector3d::Zero();
  double bn = std::numeric_limits<double>::infinity();
  const auto offer = [&](const Eigen::Vector3d& p) {
    const double n = p.squaredNorm();
    if (n < bn && optimal(p)) {
      bn = n;
      best = p;
    }
  };
  const std::size_t n = g.size();
  for (std::size_t i = 0; i < n; ++i) offer(g[i]);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const Eigen::Vector3d e = g[j] - g[i];
      const double l2 = e.squaredNorm();
      if (!(l2 > 0)) continue;
      const double t = -g[i].dot(e) / l2;
      if (t > 0 && t < 1) offer(g[i] + t * e);
    }
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      for (std::size_t l = j + 1; l < n; ++l) {
        // Origin projected onto the plane of the triangle g_i g_j g_l, kept if inside it.
        const Eigen::Vector3d e1 = g[j] - g[i], e2 = g[l] - g[i];
        const double a = e1.dot(e1), b = e1.dot(e2), c = e2.dot(e2), d = -g[i].dot(e1), e = -g[i].dot(e2);
        const double det = a * c - b * b;
        if (!(det > 1e-14 * a * c)) continue;
        const double u = (c * d - b * e) / det, w = (a * e - b * d) / det;
        if (u > 0 && w > 0 && u + w < 1) offer(g[i] + u * e1 + w * e2);
      }
  return std::isfinite(bn) ? best : Eigen::Vector3d::Zero();
}

// The directions v may move in: the identity for an interior vertex, the tangent plane of its current
// surface star for a surface vertex, the chord between its two curve neighbours for a curve vertex.
Eigen::Matrix3d tangent_projector(const TetConnectivity& mesh, const VertexRoles& roles, int32_t v) {
  const auto vi = static_cast<std::size_t>(v);
  if (roles.role[vi] == VertexRole::Surface) {
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    auto [b, e] = roles.star_of(v);
    for (const int32_t* s = b; s != e; ++s) {
      const auto& t = roles.triangles[static_cast<std::size_t>(*s)].v;
      const Eigen::Vector3d& p0 = mesh.vertices[static_cast<std::size_t>(t[0])];
      n += (mesh.vertices[static_cast<std::size_t>(t[1])] - p0).cross(mesh.vertices[static_cast<std::size_t>(t[2])] - p0);
    }
    if (n.squaredNorm() > 0) n.normalize();
    return Eigen::Matrix3d::Identity() - n * n.transpose();
  }
  if (roles.role[vi] == VertexRole::Curve) {
    Eigen::Vector3d t = mesh.vertices[static_cast<std::size_t>(roles.curve[vi][1])] -
                        mesh.vertices[static_cast<std::size_t>(roles.curve[vi][0])];
    if (t.squaredNorm() > 0) t.normalize();
    return t * t.transpose();
  }
  return Eigen::Matrix3d::Identity();
}

// The combined quality of tet t with v at x.
double combined_at(const TetConnectivity& mesh, int32_t t, int32_t v, const Eigen::Vector3d& x,
                   const SmoothVerticesParams& params) {
  const auto& k = mesh.tets[static_cast<std::size_t>(t)];
  const auto P = [&](int i) -> const Eigen::Vector3d& {
    const int32_t w = k[static_cast<std::size_t>(i)];
    return w == v ? x : mesh.vertices[static_cast<std::size_t>(w)];
  };
  return smoothing_quality(P(0), P(1), P(2), P(3), params);
}

double min_combined_at(const TetConnectivity& mesh, int32_t v, const Eigen::Vector3d& x,
                       const SmoothVerticesParams& params) {
  if (params.dihedral_weight <= 0) return min_quality_at(mesh, v, x);
  double q = std::numeric_limits<double>::infinity();
  for (int32_t t : mesh.tets_of(v)) q = std::min(q, combined_at(mesh, t, v, x, params));
  return q;
}

// Whether every tet around v, with v at y, has combined quality above `threshold`, looking at the tets in
// `order` (indices into tets_of(v), the likely worst first) and stopping at the first that is not; q is
// the minimum when true.
bool combined_above(const TetConnectivity& mesh, int32_t v, const Eigen::Vector3d& y, const SmoothVerticesParams& params,
                    double threshold, const std::vector<int>& order, double& q) {
  const auto& tets = mesh.tets_of(v);
  q = std::numeric_limits<double>::infinity();
  for (int i : order) {
    const auto& k = mesh.tets[static_cast<std::size_t>(tets[static_cast<std::size_t>(i)])];
    const auto P = [&](int j) -> const Eigen::Vector3d& {
      const int32_t w = k[static_cast<std::size_t>(j)];
      return w == v ? y : mesh.vertices[static_cast<std::size_t>(w)];
    };
    // Joe–Liu bounds the combined quality from above: no need for the dihedral part when it already fails.
    const double jl = joe_liu_fast(P(0), P(1), P(2), P(3));
    if (!(jl > threshold)) return false;
    const double c = params.dihedral_weight > 0 ? smoothing_quality(P(0), P(1), P(2), P(3), params) : jl;
    if (!(c > threshold)) return false;
    q = std::min(q, c);
  }
  return true;
}

// Combined quality of each tet around v at x and its gradient in x (analytic for Joe–Liu alone, central
// differences of step `fd` for the combined measure (forward: half the evaluations of central ones) where it can be active, the Joe–Liu gradient elsewhere,
// which only limits the step). False if a tet would be inverted or flat.
bool combined_and_gradients(const TetConnectivity& mesh, int32_t v, const Eigen::Vector3d& x,
                            const SmoothVerticesParams& params, double fd,
                            std::vector<std::pair<double, Eigen::Vector3d>>& out) {
  // Joe–Liu and its analytic gradient for every tet; then the combined value, and for the tets that can be
  // active (within active_band of the worst) its gradient by central differences.
  if (!qualities_and_gradients(mesh, v, x, out)) return false;
  if (params.dihedral_weight <= 0) return true;
  const auto& tets = mesh.tets_of(v);
  double qmin = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].first = combined_at(mesh, tets[i], v, x, params);
    if (!(out[i].first > 0)) return false;
    qmin = std::min(qmin, out[i].first);
  }
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (out[i].first > qmin + params.active_band) continue;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d dx = Eigen::Vector3d::Zero();
      dx[k] = fd;
      out[i].second[k] = (combined_at(mesh, tets[i], v, x + dx, params) - out[i].first) / fd;
    }
  }
  return true;
}

// Max-min ascent: from x, move v to raise the worst Joe–Liu around it, the active set being the tets
// within active_band of the worst; the step is the one where a linearised inactive tet would become the
// worst, halved until the true worst improves. Returns the final worst quality (x updated).
double max_min_ascent(const TetConnectivity& mesh, const VertexRoles& roles, int32_t v, Eigen::Vector3d& x,
                      const SmoothVerticesParams& params, double h) {
  std::vector<std::pair<double, Eigen::Vector3d>> qg;
  std::vector<Eigen::Vector3d> active;
  std::vector<int> order;
  const Eigen::Matrix3d P = tangent_projector(mesh, roles, v);
  double qmin = min_combined_at(mesh, v, x, params);
  for (int it = 0; it < params.max_min_iterations; ++it) {
    if (!combined_and_gradients(mesh, v, x, params, 1e-6 * h, qg)) break;
    active.clear();
    for (const auto& [q, g] : qg)
      if (q <= qmin + params.active_band) active.push_back(P * g);
    if (active.size() > 8) active.resize(8);
    const Eigen::Vector3d d = min_norm_in_hull(active);
    const double d2 = d.squaredNorm();
    if (!(d2 > 1e-24)) break;
    // The first inactive tet whose linear model crosses the rising minimum limits the step.
    double alpha = params.initial_step * h / std::sqrt(d2);
    for (const auto& [q, g] : qg) {
      const double slope = (P * g).dot(d);
      if (q > qmin + params.active_band && slope < d2) alpha = std::min(alpha, (q - qmin) / (d2 - slope));
    }
    // Trial points are checked worst tets first, so a failing one is usually rejected after one or two.
    order.resize(qg.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      return qg[static_cast<std::size_t>(a)].first < qg[static_cast<std::size_t>(b)].first;
    });
    bool improved = false;
    for (int half = 0; half <= params.max_halvings; ++half, alpha *= 0.5) {
      const Eigen::Vector3d y = constrain_position(roles, v, x + alpha * d);
      double qy = 0;
      if (combined_above(mesh, v, y, params, qmin + 1e-9, order, qy)) {
        x = y;
        qmin = qy;
        improved = true;
        break;
      }
    }
    if (!improved) break;
  }
  return qmin;
}

// Steepest descent of ε from x (the paper's objective), each step kept only if ε decreases and the worst
// quality around v does not. Returns ε at the start (+∞ when a tet around v is already flat) and sets q0
// to the starting worst quality; x ends at the last accepted point.
double descend_energy(const TetConnectivity& mesh, const VertexRoles& roles, int32_t v, Eigen::Vector3d& x,
                      const SmoothVerticesParams& params, double& q0) {
  Eigen::Vector3d g;
  double e = smoothing_energy(mesh, v, x, params.q, params.p, &g, &q0);
  if (!std::isfinite(e)) return e;
  const double e0 = e;
  if (!(e > 0)) return e0;
  const double h = mean_edge_length(mesh, v);
  for (int it = 0; it < params.max_iterations; ++it) {
    const double gn = g.norm();
    if (!(gn > 0)) break;
    // First try the step that would zero a linear model of ε, capped at a fraction of the edge length.
    double step = std::min(params.initial_step * h, e / gn);
    bool improved = false;
    for (int half = 0; half <= params.max_halvings; ++half, step *= 0.5) {
      const Eigen::Vector3d y = constrain_position(roles, v, x - (step / gn) * g);
      if ((y - x).squaredNorm() == 0) continue;
      double qy = 0;
      const double ey = smoothing_energy(mesh, v, y, params.q, params.p, nullptr, &qy);
      if (!(ey < e) || qy < q0) continue;
      x = y;
      e = smoothing_energy(mesh, v, x, params.q, params.p, &g);
      improved = true;
      break;
    }
    if (!improved || e == 0) break;
  }
  return e0;
}

}  // namespace

// The quality the max-min phase raises: with dihedral_weight w > 0, min(Joe–Liu, w · biased sine), the
// biased sine being the least over the six dihedral angles θ of sin θ (θ <= 90°) or bias · sin θ
// (θ > 90°); with bias = sin 20° / sin 30° the sine term is equal at 20° and at 150°, and w = 0.3 / sin 20°
// puts Joe–Liu 0.3 and the dihedral bounds (20°, 150°) at the same value. With w = 0: Joe–Liu alone.
double smoothing_quality(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                        const Eigen::Vector3d& d, const SmoothVerticesParams& params) {
  return combined_quality(a, b, c, d, params.dihedral_weight, params.obtuse_bias);
}

VolumeBudget make_volume_budget(const TetConnectivity& mesh, double fraction) {
  VolumeBudget b;
  b.fraction = fraction;
  b.reference.assign(65536, 0.0);
  b.change.assign(65536, 0.0);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    if (!mesh.alive(static_cast<int32_t>(t))) continue;
    const auto& k = mesh.tets[t];
    const auto& a = mesh.vertices[static_cast<std::size_t>(k[0])];
    b.reference[mesh.materials[t]] += (mesh.vertices[static_cast<std::size_t>(k[1])] - a)
                                          .dot((mesh.vertices[static_cast<std::size_t>(k[2])] - a)
                                                   .cross(mesh.vertices[static_cast<std::size_t>(k[3])] - a)) / 6.0;
  }
  return b;
}

double smoothing_energy(const TetConnectivity& mesh, int32_t v, const Eigen::Vector3d& x, double q, double p,
                        Eigen::Vector3d* gradient, double* min_quality) {
  static const double k = 8.0 * std::pow(3.0, 2.5);
  double energy = 0, qmin = std::numeric_limits<double>::infinity();
  if (gradient) gradient->setZero();
  for (int32_t t : mesh.tets_of(v)) {
    const auto& tet = mesh.tets[static_cast<std::size_t>(t)];
    int li = 0;
    while (tet[static_cast<std::size_t>(li)] != v) ++li;
    const auto* perm = kEven[li];
    const Eigen::Vector3d& b = mesh.vertices[static_cast<std::size_t>(tet[static_cast<std::size_t>(perm[1])])];
    const Eigen::Vector3d& c = mesh.vertices[static_cast<std::size_t>(tet[static_cast<std::size_t>(perm[2])])];
    const Eigen::Vector3d& d = mesh.vertices[static_cast<std::size_t>(tet[static_cast<std::size_t>(perm[3])])];
    const Eigen::Vector3d xb = b - x, xc = c - x, xd = d - x;
    const double vol = xb.dot(xc.cross(xd)) / 6.0;
    const double s = xb.squaredNorm() + xc.squaredNorm() + xd.squaredNorm() + (c - b).squaredNorm() +
                     (d - b).squaredNorm() + (d - c).squaredNorm();
    if (!(vol > 0) || !(s > 0)) {
      if (min_quality) *min_quality = 0;
      return std::numeric_limits<double>::infinity();
    }
    const double s15 = s * std::sqrt(s);
    const double Q = k * vol / s15;
    qmin = std::min(qmin, Q);
    const double excess = 1.0 / Q - q;
    if (excess <= 0) continue;
    energy += power(excess, p);
    if (gradient) {
      const Eigen::Vector3d dV = -(c - b).cross(d - b) / 6.0;
      const Eigen::Vector3d dS = -2.0 * (xb + xc + xd);
      const Eigen::Vector3d dQ = k * (dV / s15 - 1.5 * vol / (s15 * s) * dS);
      *gradient += p * power(excess, p - 1) * (-dQ / (Q * Q));
    }
  }
  if (min_quality) *min_quality = qmin;
  return energy;
}

namespace {

// A vertex's smoothing move computed on a fixed snapshot of the mesh, before its volume gate: the
// candidate positions in the order they are tried (the optimum, then up to three halvings back towards the
// start; for interior vertices only the optimum), each already known to improve the tets around v, and
// the interface deviation gate's verdict on the snapshot up to the first candidate that passes it (1 pass,
// 0 fail, -1 not evaluated: the later ones are needed only if the volume budget refuses the earlier).
struct Proposal {
  OpOutcome outcome = OpOutcome::Failed;  // Applied: some candidate exists (pending the volume gate)
  int count = 0;
  std::array<Eigen::Vector3d, 4> x;
  std::array<int8_t, 4> fan{};
};

// Everything of smooth_vertex that reads the mesh only (so vertices no tet shares can be proposed in
// parallel): the optimisation and, for surface and curve vertices, the deviation gate at each candidate.
void propose(const TetConnectivity& mesh, const VertexRoles& roles, int32_t v, const SmoothVerticesParams& params,
             Proposal& out) {
  out = {};
  const auto vi = static_cast<std::size_t>(v);
  const VertexRole role = roles.role[vi];
  if (role == VertexRole::Corner) {
    out.outcome = OpOutcome::NotApplicable;
    return;
  }
  const Eigen::Vector3d start = mesh.vertices[vi];
  Eigen::Vector3d x = start;
  double q0 = 0;
  const double e0 = descend_energy(mesh, roles, v, x, params, q0);
  if (!std::isfinite(e0)) {
    out.outcome = OpOutcome::NotApplicable;
    return;
  }
  const double h = mean_edge_length(mesh, v);
  // Then the non-smooth max-min ascent on the worst tets, for vertices whose worst tet is still bad. The
  // move is judged in the max-min phase's measure (combined_quality; Joe–Liu when dihedral_weight is 0).
  const double c0 = min_combined_at(mesh, v, start, params);
  if (min_combined_at(mesh, v, x, params) < c0) x = start;  // ε descent traded dihedral angles for Joe–Liu
  if (params.max_min_iterations > 0 && min_combined_at(mesh, v, x, params) < params.smooth_below)
    max_min_ascent(mesh, roles, v, x, params, h);
  const double qx = min_combined_at(mesh, v, x, params);
  // Kept if the worst tet got better, or ε went down without the worst getting worse.
  const auto improves = [&](const Eigen::Vector3d& y, double qy) {
    if (qy > c0 + params.min_gain) return true;
    if (qy < c0) return false;
    return smoothing_energy(mesh, v, y, params.q, params.p) < (1 - params.min_energy_drop) * e0;
  };
  if ((x - start).squaredNorm() == 0 || !improves(x, qx)) return;
  out.outcome = OpOutcome::Applied;
  if (role == VertexRole::Interior) {
    out.x[0] = x;
    out.fan[0] = 1;
    out.count = 1;
    return;
  }
  // The interface gates are checked at the optimum and then on the way back towards the start (every point
  // of that segment, once constrained, must still improve on the start).
  bool passed = false;
  for (int back = 0; back < 4; ++back) {
    if (back > 0) {
      x = constrain_position(roles, v, 0.5 * (x + start));
      if (!improves(x, min_combined_at(mesh, v, x, params))) continue;
    }
    const auto k = static_cast<std::size_t>(out.count++);
    out.x[k] = x;
    out.fan[k] = -1;
    if (!passed) {
      passed = fan_within(roles, mesh.vertices, v, x, params.max_surface_deviation);
      out.fan[k] = passed ? 1 : 0;
    }
  }
}

// The vertices whose positions v's deviation gate reads (beyond v): those of the surface triangles around
// the vertices of v's star, and of the exposed faces of the removed caps around v.
template <class F>
void for_gate_vertices(const VertexRoles& roles, int32_t v, F&& f) {
  auto [b, e] = roles.star_of(v);
  for (const int32_t* it = b; it != e; ++it)
    for (int32_t w : roles.triangles[static_cast<std::size_t>(*it)].v) {
      auto [wb, we] = roles.star_of(w);
      for (const int32_t* jt = wb; jt != we; ++jt)
        for (int32_t u : roles.triangles[static_cast<std::size_t>(*jt)].v) f(u);
    }
  auto it = std::lower_bound(roles.cap_vertices.begin(), roles.cap_vertices.end(), std::pair<int32_t, int32_t>{v, -1});
  for (; it != roles.cap_vertices.end() && it->first == v; ++it)
    for (const auto& tri : roles.caps[static_cast<std::size_t>(it->second)].exposed)
      for (int32_t u : tri) f(u);
}

// Apply a proposal: the first candidate within the volume budget whose deviation gate passes (re-checked on
// the current mesh when `stale`, i.e. a vertex it reads moved after the proposal was made).
OpOutcome commit(TetConnectivity& mesh, const VertexRoles& roles, int32_t v, const SmoothVerticesParams& params,
                 VolumeBudget* budget, Proposal& prop, bool stale) {
  if (prop.outcome != OpOutcome::Applied) return prop.outcome;
  const auto vi = static_cast<std::size_t>(v);
  if (roles.role[vi] == VertexRole::Interior) {
    mesh.vertices[vi] = prop.x[0];
    mesh.moved(v);
    return OpOutcome::Applied;
  }
  for (int i = 0; i < prop.count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Eigen::Vector3d& x = prop.x[k];
    const auto dv = volume_changes(mesh, v, x);
    if (budget && !within_budget(*budget, dv)) continue;
    const bool fan = stale || prop.fan[k] < 0 ? fan_within(roles, mesh.vertices, v, x, params.max_surface_deviation)
                                              : prop.fan[k] == 1;
    if (!fan) continue;
    if (budget)
      for (const auto& [m, d] : dv) budget->change[m] += d;
    mesh.vertices[vi] = x;
    mesh.moved(v);
    return OpOutcome::Applied;
  }
  return OpOutcome::Failed;
}

}  // namespace

OpOutcome smooth_vertex(TetConnectivity& mesh, const VertexRoles& roles, int32_t v, const SmoothVerticesParams& params,
                        VolumeBudget* budget) {
  Proposal prop;
  propose(mesh, roles, v, params, prop);
  return commit(mesh, roles, v, params, budget, prop, false);
}

SmoothPassCounts smooth_vertices(TetConnectivity& mesh, const VertexRoles& roles, const SmoothVerticesParams& params,
                                 VolumeBudget* budget, std::vector<uint64_t>* tried) {
  if (tried) tried->resize(mesh.vertices.size(), 0);
  // Worst incident quality per vertex, for the vertices of the bad tets.
  std::vector<double> worst(mesh.vertices.size(), std::numeric_limits<double>::infinity());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    if (!mesh.alive(static_cast<int32_t>(t))) continue;
    const double q = mesh.quality(static_cast<int32_t>(t));
    if (q >= params.smooth_below) continue;
    for (int32_t v : mesh.tets[t]) worst[static_cast<std::size_t>(v)] = std::min(worst[static_cast<std::size_t>(v)], q);
  }
  std::vector<std::pair<double, int32_t>> order;
  for (std::size_t v = 0; v < worst.size(); ++v)
    if (std::isfinite(worst[v]) && roles.role[v] != VertexRole::Corner &&
        (!tried || mesh.stamp(static_cast<int32_t>(v)) > (*tried)[v]))
      order.push_back({worst[v], static_cast<int32_t>(v)});
  std::sort(order.begin(), order.end());
  SmoothPassCounts c;
  if (!params.rounds) {
    for (const auto& [q, v] : order) {
      ++c.attempts;
      if (smooth_vertex(mesh, roles, v, params, budget) == OpOutcome::Applied) ++c.successes;
      if (tried) (*tried)[static_cast<std::size_t>(v)] = mesh.clock();
    }
    return c;
  }
  // Rounds of independent vertices (no two share a tet): greedy colouring in worst-first order, each vertex
  // taking the first round none of its earlier-coloured neighbours has. Within a round every vertex's move
  // is proposed on the same snapshot (in parallel with params.parallel; the tets around the vertices are
  // disjoint, so the proposals do not interact), then committed in worst-first order, which is where the
  // volume budget is charged and a deviation gate whose surface neighbourhood moved in this round is re-run.
  // The result does not depend on the number of threads.
  const std::size_t n = order.size();
  std::vector<int32_t> colour_of(mesh.vertices.size(), -1);
  std::vector<int32_t> rounds_of(n);
  int32_t rounds = 0;
  {
    std::vector<uint64_t> used;  // bit set of neighbour colours (colours beyond 63 scanned linearly)
    std::vector<int32_t> neighbour_colours;
    for (std::size_t i = 0; i < n; ++i) {
      const int32_t v = order[i].second;
      neighbour_colours.clear();
      uint64_t bits = 0;
      for (int32_t t : mesh.tets_of(v))
        for (int32_t w : mesh.tets[static_cast<std::size_t>(t)]) {
          const int32_t cw = colour_of[static_cast<std::size_t>(w)];
          if (w == v || cw < 0) continue;
          if (cw < 64) bits |= uint64_t{1} << cw;
          else neighbour_colours.push_back(cw);
        }
      int32_t col = 0;
      while (col < 64 && (bits >> col & 1)) ++col;
      if (col == 64)
        while (std::find(neighbour_colours.begin(), neighbour_colours.end(), col) != neighbour_colours.end()) ++col;
      colour_of[static_cast<std::size_t>(v)] = col;
      rounds_of[i] = col;
      rounds = std::max(rounds, col + 1);
    }
  }
  // Members of each round, in worst-first order.
  std::vector<int32_t> offsets(static_cast<std::size_t>(rounds) + 1, 0), members(n);
  for (std::size_t i = 0; i < n; ++i) ++offsets[static_cast<std::size_t>(rounds_of[i]) + 1];
  for (int32_t r = 0; r < rounds; ++r) offsets[static_cast<std::size_t>(r) + 1] += offsets[static_cast<std::size_t>(r)];
  {
    std::vector<int32_t> fill(offsets.begin(), offsets.end() - 1);
    for (std::size_t i = 0; i < n; ++i) members[static_cast<std::size_t>(fill[static_cast<std::size_t>(rounds_of[i])]++)] = order[i].second;
  }
  std::vector<Proposal> props;
  std::vector<int32_t> moved_in_round(mesh.vertices.size(), -1);
  for (int32_t r = 0; r < rounds; ++r) {
    const int32_t b = offsets[static_cast<std::size_t>(r)], e = offsets[static_cast<std::size_t>(r) + 1];
    props.resize(static_cast<std::size_t>(e - b));
    const auto work = [&](int32_t i) {
      propose(mesh, roles, members[static_cast<std::size_t>(i)], params, props[static_cast<std::size_t>(i - b)]);
    };
    if (params.parallel)
      tbb::parallel_for(tbb::blocked_range<int32_t>(b, e, 16), [&](const tbb::blocked_range<int32_t>& range) {
        for (int32_t i = range.begin(); i != range.end(); ++i) work(i);
      });
    else
      for (int32_t i = b; i < e; ++i) work(i);
    for (int32_t i = b; i < e; ++i) {
      const int32_t v = members[static_cast<std::size_t>(i)];
      Proposal& prop = props[static_cast<std::size_t>(i - b)];
      bool stale = false;
      if (prop.outcome == OpOutcome::Applied && roles.role[static_cast<std::size_t>(v)] != VertexRole::Interior)
        for_gate_vertices(roles, v, [&](int32_t u) {
          if (u != v && moved_in_round[static_cast<std::size_t>(u)] == r) stale = true;
        });
      ++c.attempts;
      if (commit(mesh, roles, v, params, budget, prop, stale) == OpOutcome::Applied) {
        ++c.successes;
        moved_in_round[static_cast<std::size_t>(v)] = r;
      }
      if (tried) (*tried)[static_cast<std::size_t>(v)] = mesh.clock();
    }
  }
  return c;
}

}  // namespace hewmesh::quality
