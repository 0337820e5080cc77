#include <hewmesh/quality/offset_surface_vertex.h>
#include <hewmesh/quality/surface_deviation.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

namespace hewmesh::quality {
namespace {

// The worst smoothing_quality around v with v at x, 0 if a tet would be inverted or flat.
double worst_around(const TetConnectivity& mesh, int32_t v, const Eigen::Vector3d& x, const SmoothVerticesParams& q) {
  double worst = std::numeric_limits<double>::infinity();
  for (int32_t t : mesh.tets_of(v)) {
    const auto& k = mesh.tets[static_cast<std::size_t>(t)];
    const auto P = [&](int i) -> const Eigen::Vector3d& {
      const int32_t w = k[static_cast<std::size_t>(i)];
      return w == v ? x : mesh.vertices[static_cast<std::size_t>(w)];
    };
    const double qt = smoothing_quality(P(0), P(1), P(2), P(3), q);
    if (!(qt > 0)) return 0;
    worst = std::min(worst, qt);
  }
  return worst;
}

}  // namespace

OpOutcome offset_surface_vertex(TetConnectivity& mesh, VertexRoles& roles, int32_t v,
                                const OffsetSurfaceVertexParams& params, VolumeBudget* budget) {
  const auto vi = static_cast<std::size_t>(v);
  const VertexRole role = roles.role[vi];
  if (role != VertexRole::Surface && (role != VertexRole::Curve || !params.curves)) return OpOutcome::NotApplicable;
  const auto cap = std::lower_bound(roles.cap_vertices.begin(), roles.cap_vertices.end(), std::pair<int32_t, int32_t>{v, -1});
  if (cap != roles.cap_vertices.end() && cap->first == v) return OpOutcome::NotApplicable;
  // The directions: the star's normal for a surface vertex; for a curve vertex, kCurveDirections evenly
  // spread in the plane normal to the chord between its curve neighbours.
  std::vector<Eigen::Vector3d> dirs;
  if (role == VertexRole::Surface) {
    Eigen::Vector3d n = star_normal(roles, mesh.vertices, v);
    if (!(n.squaredNorm() > 0)) return OpOutcome::NotApplicable;
    dirs = {n.normalized(), -n.normalized()};
  } else {
    const Eigen::Vector3d chord = mesh.vertices[static_cast<std::size_t>(roles.curve[vi][1])] -
                                  mesh.vertices[static_cast<std::size_t>(roles.curve[vi][0])];
    if (!(chord.squaredNorm() > 0)) return OpOutcome::NotApplicable;
    const Eigen::Vector3d t = chord.normalized();
    const Eigen::Vector3d u = t.unitOrthogonal(), w = t.cross(u);
    constexpr int kCurveDirections = 8;
    for (int k = 0; k < kCurveDirections; ++k) {
      const double a = 2 * M_PI * k / kCurveDirections;
      dirs.push_back(std::cos(a) * u + std::sin(a) * w);
    }
  }
  const Eigen::Vector3d x0 = mesh.vertices[vi];
  const double q0 = worst_around(mesh, v, x0, params.quality);
  std::vector<std::pair<double, Eigen::Vector3d>> trials;  // (−quality, offset): best first after sorting
  for (int k = 1; k <= params.steps; ++k)
    for (const Eigen::Vector3d& d : dirs) {
      const Eigen::Vector3d off = (k * params.max_surface_deviation / params.steps) * d;
      const double q = worst_around(mesh, v, x0 + off, params.quality);
      if (q > q0 + params.min_gain) trials.push_back({-q, off});
    }
  std::sort(trials.begin(), trials.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [negq, off] : trials) {
    const Eigen::Vector3d x = x0 + off;
    if (!fan_within(roles, mesh.vertices, v, x, params.max_surface_deviation)) continue;
    const auto dv = volume_changes(mesh, v, x);
    if (budget && !within_budget(*budget, dv)) continue;
    if (budget)
      for (const auto& [m, d] : dv) budget->change[m] += d;
    if (roles.shift.size() != roles.role.size()) roles.shift.resize(roles.role.size(), Eigen::Vector3d::Zero());
    roles.shift[vi] += x - x0;
    mesh.vertices[vi] = x;
    mesh.moved(v);
    return OpOutcome::Applied;
  }
  return OpOutcome::Failed;
}

}  // namespace hewmesh::quality
