#include <hewmesh/quality/smooth_vertices.h>
#include <hewmesh/core/material_volumes.h>
#include <hewmesh/core/progress_meter.h>
#include <hewmesh/error.h>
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

// x^p, with the common integer exponents done by multiplication.
double power(double x, double p) {
  if (p == 2) return x * x;
  if (p == 1) return x;
  if (p == 3) return x * x * x;
  if (p == 4) return (x * x) * (x * x);
  return std::pow(x, p);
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
Eigen::Matrix3d tangent_projector(const core::TetConnectivity& mesh, const VertexRoles& roles, int32_t v) {
  const auto vi = static_cast<std::size_t>(v);
  if (roles.role[vi] == VertexRole::Surface) {
    Eigen::Vector3d n = star_normal(roles, mesh.vertices, v);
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

// The tets around v as seen from v, gathered once per vertex: the other vertices do not move while v is
// optimised, so every trial position is evaluated on this copy (no index chasing through the mesh). Per tet
// the opposite face (b, c, d) in an even order, so that (x, b, c, d) is positively oriented like the tet,
// and the constants of Joe–Liu as a function of x: with N = (c−b)×(d−b) the volume is N·(b−x)/6 (linear in
// x, gradient −N/6) and Σe² = |b−x|² + |c−x|² + |d−x|² + F, F the face's own squared edges. For a positive
// tet (x, b, c, d) the outward face normals are N (opposite x), (d−x)×(c−x) (opposite b), (b−x)×(d−x)
// (opposite c) and (c−x)×(b−x) (opposite d), which is what smoothing_quality's orientation test picks.
struct StarTet {
  Eigen::Vector3d b, c, d, N;
  double F = 0, N2 = 0;
};

class Star {
 public:
  std::vector<StarTet> tets;  // in tets_of(v) order
  double h = 0;               // mean edge length around v
  const SmoothVerticesParams* params = nullptr;

  void gather(const core::TetConnectivity& mesh, int32_t v, const SmoothVerticesParams& p) {
    const auto& ts = mesh.tets_of(v);
    gather(mesh, v, mesh.vertices[static_cast<std::size_t>(v)], ts.size(),
           [&](std::size_t i) -> const std::array<int32_t, 4>& { return mesh.tets[static_cast<std::size_t>(ts[i])]; }, p);
  }
  // The same from a list of tets holding v, v at x (the other vertices from the mesh).
  template <class TetAt>
  void gather(const core::TetConnectivity& mesh, int32_t v, const Eigen::Vector3d& x, std::size_t count, TetAt&& tet_at,
              const SmoothVerticesParams& p) {
    params = &p;
    tets.resize(count);
    double sum = 0;
    for (std::size_t i = 0; i < count; ++i) {
      const auto& tet = tet_at(i);
      int li = 0;
      while (tet[static_cast<std::size_t>(li)] != v) ++li;
      const auto* perm = kEven[li];
      StarTet& s = tets[i];
      s.b = mesh.vertices[static_cast<std::size_t>(tet[static_cast<std::size_t>(perm[1])])];
      s.c = mesh.vertices[static_cast<std::size_t>(tet[static_cast<std::size_t>(perm[2])])];
      s.d = mesh.vertices[static_cast<std::size_t>(tet[static_cast<std::size_t>(perm[3])])];
      s.N = (s.c - s.b).cross(s.d - s.b);
      s.N2 = s.N.squaredNorm();
      s.F = (s.c - s.b).squaredNorm() + (s.d - s.b).squaredNorm() + (s.d - s.c).squaredNorm();
      sum += (s.b - x).norm() + (s.c - x).norm() + (s.d - x).norm();
    }
    h = count == 0 ? 0 : sum / (3.0 * static_cast<double>(count));
  }
  std::size_t size() const { return tets.size(); }

  // Joe–Liu of tet i with v at x (<= 0 when inverted or flat), as joe_liu_fast.
  double jl(std::size_t i, const Eigen::Vector3d& x) const {
    const StarTet& s = tets[i];
    const Eigen::Vector3d xb = s.b - x;
    const double S = xb.squaredNorm() + (s.c - x).squaredNorm() + (s.d - x).squaredNorm() + s.F;
    if (S <= 0) return 0;
    return kJoeLiu * (s.N.dot(xb) / 6.0) / (S * std::sqrt(S));
  }

  // smoothing_quality of tet i with v at x.
  double combined(std::size_t i, const Eigen::Vector3d& x) const {
    const StarTet& s = tets[i];
    const Eigen::Vector3d xb = s.b - x, xc = s.c - x, xd = s.d - x;
    const double S = xb.squaredNorm() + xc.squaredNorm() + xd.squaredNorm() + s.F;
    if (S <= 0) return 0;
    const double jl = kJoeLiu * (s.N.dot(xb) / 6.0) / (S * std::sqrt(S));
    if (params->dihedral_weight <= 0 || !(jl > 0)) return jl;
    return std::min(jl, params->dihedral_weight * biased_sine(s, xb, xc, xd));
  }

  // The least biased dihedral sine of tet i (see smoothing_quality), its outward normals as above.
  double biased_sine(const StarTet& s, const Eigen::Vector3d& xb, const Eigen::Vector3d& xc,
                     const Eigen::Vector3d& xd) const {
    const Eigen::Vector3d n[4] = {s.N, xd.cross(xc), xb.cross(xd), xc.cross(xb)};
    const double n2[4] = {s.N2, n[1].squaredNorm(), n[2].squaredNorm(), n[3].squaredNorm()};
    for (double q : n2)
      if (!(q > 0)) return 0;
    const double worst2 = core::least_biased_sine2(n, n2, params->obtuse_bias);
    return std::sqrt(worst2);
  }

  // The worst Joe–Liu around v at x (0 if a tet would be inverted or flat).
  double min_jl(const Eigen::Vector3d& x) const {
    double q = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < tets.size(); ++i) {
      const double qi = jl(i, x);
      if (!(qi > 0)) return 0;
      q = std::min(q, qi);
    }
    return q;
  }

  double min_combined(const Eigen::Vector3d& x) const {
    if (params->dihedral_weight <= 0) return min_jl(x);
    double q = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < tets.size(); ++i) q = std::min(q, combined(i, x));
    return q;
  }

  // ε at x (as smoothing_energy: +∞ if a tet would be inverted or flat), optionally its gradient and the
  // worst Joe–Liu. With `floor`, stops (returning +∞) as soon as a tet's Joe–Liu is below it: a trial point
  // that would lower the worst quality is refused anyway.
  double energy(const Eigen::Vector3d& x, double q, double p, Eigen::Vector3d* gradient, double* min_quality,
                double floor = -std::numeric_limits<double>::infinity()) const {
    double e = 0, qmin = std::numeric_limits<double>::infinity();
    if (gradient) gradient->setZero();
    for (const StarTet& s : tets) {
      const Eigen::Vector3d xb = s.b - x, xc = s.c - x, xd = s.d - x;
      const double vol = s.N.dot(xb) / 6.0;
      const double S = xb.squaredNorm() + xc.squaredNorm() + xd.squaredNorm() + s.F;
      if (!(vol > 0) || !(S > 0)) {
        if (min_quality) *min_quality = 0;
        return std::numeric_limits<double>::infinity();
      }
      const double s15 = S * std::sqrt(S);
      const double Q = kJoeLiu * vol / s15;
      if (Q < floor) return std::numeric_limits<double>::infinity();
      qmin = std::min(qmin, Q);
      const double excess = 1.0 / Q - q;
      if (excess <= 0) continue;
      e += power(excess, p);
      if (gradient) {
        const Eigen::Vector3d dQ = kJoeLiu * (-s.N / 6.0 / s15 + 3.0 * vol / (s15 * S) * (xb + xc + xd));
        *gradient += p * power(excess, p - 1) * (-dQ / (Q * Q));
      }
    }
    if (min_quality) *min_quality = qmin;
    return e;
  }

  // Joe–Liu of every tet at x and its analytic gradient (false if a tet would be inverted or flat).
  bool qualities_and_gradients(const Eigen::Vector3d& x, std::vector<std::pair<double, Eigen::Vector3d>>& out) const {
    out.resize(tets.size());
    for (std::size_t i = 0; i < tets.size(); ++i) {
      const StarTet& s = tets[i];
      const Eigen::Vector3d xb = s.b - x, xc = s.c - x, xd = s.d - x;
      const double vol = s.N.dot(xb) / 6.0;
      const double S = xb.squaredNorm() + xc.squaredNorm() + xd.squaredNorm() + s.F;
      if (!(vol > 0) || !(S > 0)) return false;
      const double s15 = S * std::sqrt(S);
      out[i] = {kJoeLiu * vol / s15, kJoeLiu * (-s.N / 6.0 / s15 + 3.0 * vol / (s15 * S) * (xb + xc + xd))};
    }
    return true;
  }

  // Combined quality of each tet at x and its gradient: Joe–Liu's analytic one, and where the combined
  // measure can be active (within active_band of the worst) the gradient of its active piece, the biased
  // sine of the worst dihedral angle when that is below Joe–Liu (analytic; forward differences of step fd
  // where that sine is ~0). Elsewhere the Joe–Liu gradient, which only limits the step. False if a tet
  // would be inverted or flat.
  bool combined_and_gradients(const Eigen::Vector3d& x, double fd,
                              std::vector<std::pair<double, Eigen::Vector3d>>& out) const {
    if (!qualities_and_gradients(x, out)) return false;
    if (params->dihedral_weight <= 0) return true;
    thread_local std::vector<double> jls;
    jls.resize(out.size());
    double qmin = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < out.size(); ++i) {
      jls[i] = out[i].first;
      out[i].first = combined(i, x);
      if (!(out[i].first > 0)) return false;
      qmin = std::min(qmin, out[i].first);
    }
    for (std::size_t i = 0; i < out.size(); ++i) {
      if (out[i].first > qmin + params->active_band || out[i].first >= jls[i]) continue;  // Joe–Liu's is right
      if (sine_gradient(tets[i], x, out[i].second)) continue;
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d dx = Eigen::Vector3d::Zero();
        dx[k] = fd;
        out[i].second[k] = (combined(i, x + dx) - out[i].first) / fd;
      }
    }
    return true;
  }

  // The gradient in x of dihedral_weight × the least biased dihedral sine of tet s (false where that sine is
  // ~0, so its square root has no usable derivative). With c = n_k·n_l, A = |n_k|², B = |n_l|², the squared
  // sine is 1 − c²/(AB), whose derivative in n_k is 2c/(AB)·(c n_k/A − n_l); n_1 = (d−x)×(c−x) moves by
  // δ×(d−c) when x moves by δ, so its part of the x-gradient is (d−c)×∂/∂n_1, likewise (b−d)× for n_2 and
  // (c−b)× for n_3 (n_0 does not depend on x).
  bool sine_gradient(const StarTet& s, const Eigen::Vector3d& x, Eigen::Vector3d& grad) const {
    const Eigen::Vector3d xb = s.b - x, xc = s.c - x, xd = s.d - x;
    const Eigen::Vector3d n[4] = {s.N, xd.cross(xc), xb.cross(xd), xc.cross(xb)};
    const double n2[4] = {s.N2, n[1].squaredNorm(), n[2].squaredNorm(), n[3].squaredNorm()};
    for (double q : n2)
      if (!(q > 0)) return false;
    const double bias2 = params->obtuse_bias * params->obtuse_bias;
    double worst2 = 1, scale2 = 1;
    int wk = -1, wl = -1;
    for (int k = 0; k < 4; ++k)
      for (int l = k + 1; l < 4; ++l) {
        const double nn = n[k].dot(n[l]);
        const double s2 = std::max(0.0, 1 - nn * nn / (n2[k] * n2[l]));
        const double b2 = nn > 0 ? bias2 : 1.0;
        if (b2 * s2 < worst2) {
          worst2 = b2 * s2;
          scale2 = b2;
          wk = k;
          wl = l;
        }
      }
    if (wk < 0 || !(worst2 > 1e-12)) return false;
    const double c = n[wk].dot(n[wl]), A = n2[wk], B = n2[wl];
    const double f = 2 * c / (A * B);
    const Eigen::Vector3d dk = f * (c / A * n[wk] - n[wl]), dl = f * (c / B * n[wl] - n[wk]);
    const Eigen::Vector3d axis[4] = {Eigen::Vector3d::Zero(), s.d - s.c, s.b - s.d, s.c - s.b};
    Eigen::Vector3d ds2 = Eigen::Vector3d::Zero();
    if (wk > 0) ds2 += axis[wk].cross(dk);
    ds2 += axis[wl].cross(dl);  // wl > wk >= 0
    // d(w·√(b²·s²)) = w·b²·ds² / (2√(b²·s²)).
    grad = params->dihedral_weight * scale2 / (2 * std::sqrt(worst2)) * ds2;
    return true;
  }

  // Whether every tet with v at y has combined quality above `threshold`, looking at the tets in `order`
  // (the likely worst first) and stopping at the first that is not; q is the minimum when true.
  bool combined_above(const Eigen::Vector3d& y, double threshold, const std::vector<int>& order, double& q) const {
    q = std::numeric_limits<double>::infinity();
    for (int i : order) {
      const StarTet& s = tets[static_cast<std::size_t>(i)];
      const Eigen::Vector3d xb = s.b - y, xc = s.c - y, xd = s.d - y;
      const double S = xb.squaredNorm() + xc.squaredNorm() + xd.squaredNorm() + s.F;
      const double jl = S > 0 ? kJoeLiu * (s.N.dot(xb) / 6.0) / (S * std::sqrt(S)) : 0;
      // Joe–Liu bounds the combined quality from above: no need for the dihedral part when it already fails.
      if (!(jl > threshold)) return false;
      const double c = params->dihedral_weight > 0 ? std::min(jl, params->dihedral_weight * biased_sine(s, xb, xc, xd)) : jl;
      if (!(c > threshold)) return false;
      q = std::min(q, c);
    }
    return true;
  }

 private:
  static constexpr double kJoeLiu = 8.0 * 15.588457268119896;  // 8 · 3^(5/2)
};

// Max-min ascent: from x, move v to raise the worst combined quality around it (qmin at x on entry), the
// active set being the tets within active_band of the worst; the step is the one where a linearised
// inactive tet would become the worst, halved until the true worst improves. Returns the final worst
// quality (x updated).
double max_min_ascent(const core::TetConnectivity& mesh, const VertexRoles& roles, int32_t v, const Star& star,
                      Eigen::Vector3d& x, double qmin) {
  const SmoothVerticesParams& params = *star.params;
  thread_local std::vector<std::pair<double, Eigen::Vector3d>> qg;
  thread_local std::vector<Eigen::Vector3d> active;
  thread_local std::vector<int> order;
  const Eigen::Matrix3d P = tangent_projector(mesh, roles, v);
  const bool interior = roles.role[static_cast<std::size_t>(v)] == VertexRole::Interior;
  for (int it = 0; it < params.max_min_iterations; ++it) {
    if (!star.combined_and_gradients(x, 1e-6 * star.h, qg)) break;
    active.clear();
    for (const auto& [q, g] : qg)
      if (q <= qmin + params.active_band) active.push_back(interior ? g : Eigen::Vector3d(P * g));
    if (active.size() > 8) active.resize(8);
    const Eigen::Vector3d d = min_norm_in_hull(active);
    const double d2 = d.squaredNorm();
    if (!(d2 > 1e-24)) break;
    // The first inactive tet whose linear model crosses the rising minimum limits the step.
    double alpha = params.initial_step * star.h / std::sqrt(d2);
    const Eigen::Vector3d Pd = P.transpose() * d;  // (P g)·d = g·(Pᵀ d)
    for (const auto& [q, g] : qg) {
      if (!(q > qmin + params.active_band)) continue;
      const double slope = interior ? g.dot(d) : g.dot(Pd);
      if (slope < d2) alpha = std::min(alpha, (q - qmin) / (d2 - slope));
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
      if (star.combined_above(y, qmin + 1e-9, order, qy)) {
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
double descend_energy(const VertexRoles& roles, int32_t v, const Star& star, Eigen::Vector3d& x, double& q0) {
  const SmoothVerticesParams& params = *star.params;
  Eigen::Vector3d g, gy;
  double e = star.energy(x, params.q, params.p, &g, &q0);
  if (!std::isfinite(e)) return e;
  const double e0 = e;
  if (!(e > 0)) return e0;
  for (int it = 0; it < params.max_iterations; ++it) {
    const double gn = g.norm();
    if (!(gn > 0)) break;
    // First try the step that would zero a linear model of ε, capped at a fraction of the edge length.
    double step = std::min(params.initial_step * star.h, e / gn);
    bool improved = false;
    for (int half = 0; half <= params.max_halvings; ++half, step *= 0.5) {
      const Eigen::Vector3d y = constrain_position(roles, v, x - (step / gn) * g);
      if ((y - x).squaredNorm() == 0) continue;
      // A trial whose worst Joe–Liu falls below q0 is refused, so its evaluation stops there.
      const double ey = star.energy(y, params.q, params.p, &gy, nullptr, q0);
      if (!(ey < e)) continue;
      x = y;
      e = ey;
      g = gy;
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
  return core::combined_quality(a, b, c, d, params.dihedral_weight, params.obtuse_bias);
}

double smoothing_quality_gradient(const Eigen::Vector3d& x, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                  const Eigen::Vector3d& d, const SmoothVerticesParams& params,
                                  Eigen::Vector3d& gradient) {
  Star star;
  star.params = &params;
  StarTet& s = star.tets.emplace_back();
  s.b = b;
  s.c = c;
  s.d = d;
  s.N = (c - b).cross(d - b);
  s.N2 = s.N.squaredNorm();
  s.F = (c - b).squaredNorm() + (d - b).squaredNorm() + (d - c).squaredNorm();
  std::vector<std::pair<double, Eigen::Vector3d>> qg;
  gradient.setZero();
  if (!star.qualities_and_gradients(x, qg)) return 0;
  const double q = star.combined(0, x);
  gradient = qg[0].second;
  if (q < qg[0].first && !star.sine_gradient(s, x, gradient)) gradient.setZero();
  return q;
}

// Volume change per material of moving v to x, as (material, ΔV) for the materials around v.
std::vector<std::pair<uint16_t, double>> volume_changes(const core::TetConnectivity& mesh, int32_t v, const Eigen::Vector3d& x) {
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

VolumeBudget make_volume_budget(const core::TetConnectivity& mesh, double fraction) {
  VolumeBudget b;
  b.fraction = fraction;
  b.reference = core::live_material_volumes(mesh);
  b.change.assign(b.reference.size(), 0.0);
  return b;
}

double smoothing_energy(const core::TetConnectivity& mesh, int32_t v, const Eigen::Vector3d& x, double q, double p,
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
  core::OpOutcome outcome = core::OpOutcome::Failed;  // Applied: some candidate exists (pending the volume gate)
  int count = 0;
  std::array<Eigen::Vector3d, 4> x;
  std::array<int8_t, 4> fan{};
};

void propose_gathered(const core::TetConnectivity& mesh, const VertexRoles& roles, int32_t v, const Eigen::Vector3d& start,
                      const Star& star, const SmoothVerticesParams& params, Proposal& out);

// Everything of smooth_vertex that reads the mesh only (so vertices no tet shares can be proposed in
// parallel): the optimisation and, for surface and curve vertices, the deviation gate at each candidate.
void propose(const core::TetConnectivity& mesh, const VertexRoles& roles, int32_t v, const SmoothVerticesParams& params,
             Proposal& out) {
  out = {};
  const auto vi = static_cast<std::size_t>(v);
  const VertexRole role = roles.role[vi];
  if (role == VertexRole::Corner) {
    out.outcome = core::OpOutcome::NotApplicable;
    return;
  }
  thread_local Star star;
  star.gather(mesh, v, params);
  propose_gathered(mesh, roles, v, mesh.vertices[vi], star, params, out);
}

// propose's optimisation on a gathered star, v starting at `start`.
void propose_gathered(const core::TetConnectivity& mesh, const VertexRoles& roles, int32_t v, const Eigen::Vector3d& start,
                      const Star& star, const SmoothVerticesParams& params, Proposal& out) {
  const VertexRole role = roles.role[static_cast<std::size_t>(v)];
  Eigen::Vector3d x = start;
  double q0 = 0;
  const double e0 = descend_energy(roles, v, star, x, q0);
  if (!std::isfinite(e0)) {
    out.outcome = core::OpOutcome::NotApplicable;
    return;
  }
  // Then the non-smooth max-min ascent on the worst tets, for vertices whose worst tet is still bad. The
  // move is judged in the max-min phase's measure (combined_quality; Joe–Liu when dihedral_weight is 0).
  const double c0 = star.min_combined(start);
  double qx = x == start ? c0 : star.min_combined(x);
  if (qx < c0) {  // ε descent traded dihedral angles for Joe–Liu
    x = start;
    qx = c0;
  }
  if (params.max_min_iterations > 0 && qx < params.smooth_below)
    qx = max_min_ascent(mesh, roles, v, star, x, qx);
  // Kept if the worst tet got better, or ε went down without the worst getting worse.
  const auto improves = [&](const Eigen::Vector3d& y, double qy) {
    if (qy > c0 + params.min_gain) return true;
    if (qy < c0) return false;
    return star.energy(y, params.q, params.p, nullptr, nullptr) < (1 - params.min_energy_drop) * e0;
  };
  if ((x - start).squaredNorm() == 0 || !improves(x, qx)) return;
  out.outcome = core::OpOutcome::Applied;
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
      if (!improves(x, star.min_combined(x))) continue;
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
core::OpOutcome commit(core::TetConnectivity& mesh, const VertexRoles& roles, int32_t v, const SmoothVerticesParams& params,
                 VolumeBudget* budget, Proposal& prop, bool stale) {
  if (prop.outcome != core::OpOutcome::Applied) return prop.outcome;
  const auto vi = static_cast<std::size_t>(v);
  if (roles.role[vi] == VertexRole::Interior) {
    mesh.vertices[vi] = prop.x[0];
    mesh.moved(v);
    return core::OpOutcome::Applied;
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
    return core::OpOutcome::Applied;
  }
  return core::OpOutcome::Failed;
}

}  // namespace

core::OpOutcome smooth_vertex(core::TetConnectivity& mesh, const VertexRoles& roles, int32_t v, const SmoothVerticesParams& params,
                        VolumeBudget* budget) {
  Proposal prop;
  propose(mesh, roles, v, params, prop);
  return commit(mesh, roles, v, params, budget, prop, false);
}

core::OpOutcome smooth_new_vertex(const core::TetConnectivity& mesh, const VertexRoles& roles, int32_t v,
                            const std::vector<std::array<int32_t, 4>>& tets, Eigen::Vector3d& x,
                            const SmoothVerticesParams& params) {
  HEWMESH_ASSERT(roles.role[static_cast<std::size_t>(v)] == VertexRole::Interior, "smooth_new_vertex needs an interior vertex");
  thread_local Star star;
  star.gather(mesh, v, x, tets.size(), [&](std::size_t i) -> const std::array<int32_t, 4>& { return tets[i]; }, params);
  Proposal prop;
  propose_gathered(mesh, roles, v, x, star, params, prop);
  if (prop.outcome == core::OpOutcome::Applied) x = prop.x[0];  // as commit() for an interior vertex
  return prop.outcome;
}

namespace {

// The vertices of the tets below smooth_below, each with its worst incident quality, worst first: not
// corners, and with `tried` only those whose neighbourhood changed since their last attempt.
std::vector<std::pair<double, int32_t>> smoothing_order(const core::TetConnectivity& mesh, const VertexRoles& roles,
                                                        const SmoothVerticesParams& params,
                                                        const std::vector<uint64_t>* tried) {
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
  return order;
}

// Rounds of independent vertices (no two share a tet): greedy colouring in worst-first order, each vertex
// taking the first round none of its earlier-coloured neighbours has. The members of round r are
// members[offsets[r], offsets[r + 1]), in worst-first order.
struct SmoothingRounds {
  std::vector<int32_t> offsets, members;
};

SmoothingRounds colour_rounds(const core::TetConnectivity& mesh, const std::vector<std::pair<double, int32_t>>& order) {
  const std::size_t n = order.size();
  std::vector<int32_t> colour_of(mesh.vertices.size(), -1);
  std::vector<int32_t> rounds_of(n);
  int32_t rounds = 0;
  std::vector<int32_t> neighbour_colours;  // beyond 63 (the first 64 are a bit set)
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
  SmoothingRounds out;
  out.offsets.assign(static_cast<std::size_t>(rounds) + 1, 0);
  out.members.resize(n);
  for (std::size_t i = 0; i < n; ++i) ++out.offsets[static_cast<std::size_t>(rounds_of[i]) + 1];
  for (int32_t r = 0; r < rounds; ++r) out.offsets[static_cast<std::size_t>(r) + 1] += out.offsets[static_cast<std::size_t>(r)];
  std::vector<int32_t> fill(out.offsets.begin(), out.offsets.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    out.members[static_cast<std::size_t>(fill[static_cast<std::size_t>(rounds_of[i])]++)] = order[i].second;
  return out;
}

// Within a round every vertex's move is proposed on the same snapshot (in parallel with params.parallel;
// the tets around the vertices are disjoint, so the proposals do not interact), then committed in
// worst-first order, which is where the volume budget is charged and a deviation gate whose surface
// neighbourhood moved in this round is re-run. The result does not depend on the number of threads.
// Proposals do not touch the mesh, so a cancel during them leaves it as the last committed round left it.
SmoothPassCounts smooth_in_rounds(core::TetConnectivity& mesh, const VertexRoles& roles, const SmoothVerticesParams& params,
                                  VolumeBudget* budget, std::vector<uint64_t>* tried,
                                  const std::vector<std::pair<double, int32_t>>& order, core::ProgressMeter& meter) {
  const SmoothingRounds rounds = colour_rounds(mesh, order);
  const auto& members = rounds.members;
  SmoothPassCounts c;
  std::vector<Proposal> props;
  std::vector<int32_t> moved_in_round(mesh.vertices.size(), -1);
  for (int32_t r = 0; r + 1 < static_cast<int32_t>(rounds.offsets.size()); ++r) {
    const int32_t b = rounds.offsets[static_cast<std::size_t>(r)], e = rounds.offsets[static_cast<std::size_t>(r) + 1];
    props.resize(static_cast<std::size_t>(e - b));
    const auto work = [&](int32_t i) {
      propose(mesh, roles, members[static_cast<std::size_t>(i)], params, props[static_cast<std::size_t>(i - b)]);
    };
    if (params.parallel)
      tbb::parallel_for(tbb::blocked_range<int32_t>(b, e, 16), [&](const tbb::blocked_range<int32_t>& range) {
        meter.check_cancelled();
        for (int32_t i = range.begin(); i != range.end(); ++i) work(i);
      });
    else
      for (int32_t i = b; i < e; ++i) {
        if ((i - b) % 16 == 0) meter.check_cancelled();
        work(i);
      }
    for (int32_t i = b; i < e; ++i) {
      const int32_t v = members[static_cast<std::size_t>(i)];
      Proposal& prop = props[static_cast<std::size_t>(i - b)];
      bool stale = false;
      if (prop.outcome == core::OpOutcome::Applied && roles.role[static_cast<std::size_t>(v)] != VertexRole::Interior)
        for_gate_vertices(roles, v, [&](int32_t u) {
          if (u != v && moved_in_round[static_cast<std::size_t>(u)] == r) stale = true;
        });
      ++c.attempts;
      if (commit(mesh, roles, v, params, budget, prop, stale) == core::OpOutcome::Applied) {
        ++c.successes;
        moved_in_round[static_cast<std::size_t>(v)] = r;
      }
      if (tried) (*tried)[static_cast<std::size_t>(v)] = mesh.clock();
    }
  }
  return c;
}

}  // namespace

SmoothPassCounts smooth_vertices(core::TetConnectivity& mesh, const VertexRoles& roles, const SmoothVerticesParams& params,
                                 VolumeBudget* budget, std::vector<uint64_t>* tried, const Progress& progress) {
  core::ProgressMeter meter(progress);
  if (tried) tried->resize(mesh.vertices.size(), 0);
  const std::vector<std::pair<double, int32_t>> order = smoothing_order(mesh, roles, params, tried);
  if (params.rounds) return smooth_in_rounds(mesh, roles, params, budget, tried, order, meter);
  SmoothPassCounts c;
  for (const auto& [q, v] : order) {
    if (c.attempts % 16 == 0) meter.check_cancelled();
    ++c.attempts;
    if (smooth_vertex(mesh, roles, v, params, budget) == core::OpOutcome::Applied) ++c.successes;
    if (tried) (*tried)[static_cast<std::size_t>(v)] = mesh.clock();
  }
  return c;
}

}  // namespace hewmesh::quality
