#include <hewmesh/quality/smooth_vertices.h>
#include <hewmesh/quality/surface_deviation.h>

#include <Eigen/Geometry>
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

}  // namespace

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

OpOutcome smooth_vertex(TetConnectivity& mesh, const VertexRoles& roles, int32_t v, const SmoothVerticesParams& params,
                        VolumeBudget* budget) {
  const auto vi = static_cast<std::size_t>(v);
  const VertexRole role = roles.role[vi];
  if (role == VertexRole::Corner) return OpOutcome::NotApplicable;
  const Eigen::Vector3d start = mesh.vertices[vi];
  Eigen::Vector3d x = start, g;
  double q0 = 0;
  double e = smoothing_energy(mesh, v, x, params.q, params.p, &g, &q0);
  if (!(e > 0) || !std::isfinite(e)) return OpOutcome::NotApplicable;
  const double e0 = e;
  const double h = mean_edge_length(mesh, v);
  bool moved = false;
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
      improved = moved = true;
      break;
    }
    if (!improved || e == 0) break;
  }
  if (!moved) return OpOutcome::Failed;
  if (role != VertexRole::Interior) {
    // The interface gates, checked once at the optimum and then on the way back towards the start (every
    // point of that segment, once constrained, still improves on the start: ε is checked again).
    bool ok = false;
    for (int back = 0; back < 4 && !ok; ++back) {
      if (back > 0) {
        x = constrain_position(roles, v, 0.5 * (x + start));
        double qx = 0;
        const double ex = smoothing_energy(mesh, v, x, params.q, params.p, nullptr, &qx);
        if (!(ex < e0) || qx < q0) continue;
      }
      ok = fan_within(roles, mesh.vertices, v, x, params.max_surface_deviation) &&
           (!budget || within_budget(*budget, volume_changes(mesh, v, x)));
    }
    if (!ok) return OpOutcome::Failed;
    if (budget)
      for (const auto& [m, d] : volume_changes(mesh, v, x)) budget->change[m] += d;
  }
  mesh.vertices[vi] = x;
  return OpOutcome::Applied;
}

SmoothPassCounts smooth_vertices(TetConnectivity& mesh, const VertexRoles& roles, const SmoothVerticesParams& params,
                                 VolumeBudget* budget) {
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
    if (std::isfinite(worst[v]) && roles.role[v] != VertexRole::Corner) order.push_back({worst[v], static_cast<int32_t>(v)});
  std::sort(order.begin(), order.end());
  SmoothPassCounts c;
  for (const auto& [q, v] : order) {
    ++c.attempts;
    if (smooth_vertex(mesh, roles, v, params, budget) == OpOutcome::Applied) ++c.successes;
  }
  return c;
}

}  // namespace hewmesh::quality
