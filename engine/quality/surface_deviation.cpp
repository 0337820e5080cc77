#include <hewmesh/quality/surface_deviation.h>
#include <hewmesh/core/progress_meter.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace hewmesh::quality {
namespace {

using Positions = std::vector<Eigen::Vector3d>;

// The position of vertex w in a geometry where v (if >= 0) is moved to x.
struct Geometry {
  const Positions& p;
  int32_t v = -1;
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  const Eigen::Vector3d& at(int32_t w) const { return w == v ? x : p[static_cast<std::size_t>(w)]; }
};

std::array<Eigen::Vector3d, 7> samples(const Geometry& g, const std::array<int32_t, 3>& tri) {
  const Eigen::Vector3d& a = g.at(tri[0]);
  const Eigen::Vector3d& b = g.at(tri[1]);
  const Eigen::Vector3d& c = g.at(tri[2]);
  return {a, b, c, 0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a), (a + b + c) / 3.0};
}

// Squared distance from point s to the triangles (in geometry g) around the vertices of `tri`, or some
// value <= enough as soon as one is found within that (the caller needs no better).
double dist2_to_stars(const VertexRoles& roles, const Geometry& g, const std::array<int32_t, 3>& tri,
                      const Eigen::Vector3d& s, double enough) {
  // The same triangle in the other geometry is usually the closest: try it first.
  double best = (closest_point_on_triangle(s, g.at(tri[0]), g.at(tri[1]), g.at(tri[2])) - s).squaredNorm();
  if (best <= enough) return best;
  for (int32_t w : tri) {
    auto [b, e] = roles.star_of(w);
    for (const int32_t* it = b; it != e; ++it) {
      const auto& t = roles.triangles[static_cast<std::size_t>(*it)].v;
      best = std::min(best, (closest_point_on_triangle(s, g.at(t[0]), g.at(t[1]), g.at(t[2])) - s).squaredNorm());
      if (best <= enough) return best;
    }
  }
  return best;
}

// Max squared distance from triangle `tri` in geometry `from` to the local surface of geometry `to`; samples
// within sqrt(enough) are not resolved further (enough = 0: exact).
double triangle_to_stars(const VertexRoles& roles, const Geometry& from, const Geometry& to,
                         const std::array<int32_t, 3>& tri, double enough, double* sum = nullptr) {
  double worst = 0;
  for (const auto& s : samples(from, tri)) {
    const double d2 = dist2_to_stars(roles, to, tri, s, std::max(enough, sum ? 0.0 : worst));
    worst = std::max(worst, d2);
    if (sum) *sum += std::sqrt(d2);
  }
  return worst;
}

// Squared distance from s to the original stars of tri's vertices (not tri itself, which for an exposed cap
// face is no reference triangle).
double dist2_to_original_stars(const VertexRoles& roles, const std::array<int32_t, 3>& tri, const Eigen::Vector3d& s) {
  double best = std::numeric_limits<double>::infinity();
  for (int32_t w : tri) {
    auto [b, e] = roles.star_of(w);
    for (const int32_t* it = b; it != e; ++it) {
      const auto& t = roles.triangles[static_cast<std::size_t>(*it)].v;
      best = std::min(best, (closest_point_on_triangle(s, roles.original[static_cast<std::size_t>(t[0])],
                                                       roles.original[static_cast<std::size_t>(t[1])],
                                                       roles.original[static_cast<std::size_t>(t[2])]) - s)
                                .squaredNorm());
    }
  }
  return best;
}

double cap_deviation2(const VertexRoles& roles, const Geometry& now, const VertexRoles::Cap& cap) {
  const Geometry original{roles.original};
  double worst = 0;
  for (const auto& tri : cap.exposed)
    for (const auto& s : samples(now, tri)) worst = std::max(worst, dist2_to_original_stars(roles, tri, s));
  for (const auto& tri : cap.removed)
    for (const auto& s : samples(original, tri)) {
      double best = std::numeric_limits<double>::infinity();
      for (const auto& e : cap.exposed)
        best = std::min(best, (closest_point_on_triangle(s, now.at(e[0]), now.at(e[1]), now.at(e[2])) - s).squaredNorm());
      worst = std::max(worst, best);
    }
  return worst;
}

}  // namespace

double cap_deviation(const VertexRoles& roles, const Positions& current, std::size_t c, int32_t v,
                     const Eigen::Vector3d& x) {
  return std::sqrt(cap_deviation2(roles, Geometry{current, v, x}, roles.caps[c]));
}

bool fan_within(const VertexRoles& roles, const Positions& current, int32_t v, const Eigen::Vector3d& x,
                double tolerance) {
  const Geometry moved{current, v, x};
  const Geometry original{roles.original};
  const double t2 = tolerance * tolerance;
  auto [b, e] = roles.star_of(v);
  for (const int32_t* it = b; it != e; ++it) {
    const auto& tri = roles.triangles[static_cast<std::size_t>(*it)].v;
    if (triangle_to_stars(roles, moved, original, tri, t2) > t2) return false;
    if (triangle_to_stars(roles, original, moved, tri, t2) > t2) return false;
  }
  auto it = std::lower_bound(roles.cap_vertices.begin(), roles.cap_vertices.end(), std::pair<int32_t, int32_t>{v, -1});
  for (; it != roles.cap_vertices.end() && it->first == v; ++it)
    if (cap_deviation2(roles, moved, roles.caps[static_cast<std::size_t>(it->second)]) > t2) return false;
  return true;
}

SurfaceDeviation measure_surface_deviation(const VertexRoles& roles, const Positions& after, const Progress& progress) {
  core::ProgressMeter meter(progress);
  SurfaceDeviation d;
  const Geometry now{after};
  const Geometry original{roles.original};
  // Over the triangles in fixed chunks, summed in a fixed order: the maximum is exact whatever the
  // chunks (a sample cut short at a chunk's running worst cannot raise it), and the mean does not depend on
  // the threads.
  using Acc = std::pair<double, double>;  // (worst squared distance, sum of distances)
  const Acc acc = tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, roles.triangles.size(), 2048), Acc{0.0, 0.0},
      [&](const tbb::blocked_range<std::size_t>& range, Acc a) {
        meter.check_cancelled();
        double worst = a.first, sum = 0;
        for (std::size_t i = range.begin(); i != range.end(); ++i) {
          const auto& tri = roles.triangles[i];
          worst = std::max(worst, triangle_to_stars(roles, now, original, tri.v, 0.0, &sum));
          worst = std::max(worst, triangle_to_stars(roles, original, now, tri.v, worst));
        }
        return Acc{worst, a.second + sum};
      },
      [](const Acc& x, const Acc& y) { return Acc{std::max(x.first, y.first), x.second + y.second}; });
  double worst = acc.first;
  const double sum = acc.second;
  for (const auto& cap : roles.caps) worst = std::max(worst, cap_deviation2(roles, now, cap));
  d.triangles = static_cast<int64_t>(roles.triangles.size());
  d.hausdorff = std::sqrt(worst);
  d.mean = d.triangles ? sum / (7.0 * static_cast<double>(d.triangles)) : 0;
  return d;
}

}  // namespace hewmesh::quality
