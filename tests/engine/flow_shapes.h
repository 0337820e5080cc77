// Voxelised test solids for the GHO flow tests: their cuberille surfaces and distances to the true solids.
#pragma once
#include <hewmesh/flow/label_surface.h>
#include <hewmesh/surface_mesh.h>
#include <hewmesh/volume.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

namespace hewmesh::test {

// Label 1 where inside(voxel centre) holds, in an n³ grid of unit voxels.
inline LabelVolume voxelise(int n, const std::function<bool(const Eigen::Vector3d&)>& inside, uint16_t label = 1) {
  LabelVolume v(Grid::axis_aligned({n, n, n}, {1, 1, 1}));
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
        if (inside(Eigen::Vector3d(x, y, z))) v.at(x, y, z) = label;
  return v;
}

struct Sphere {
  Eigen::Vector3d centre{23.6, 23.3, 23.45};
  double radius = 20;
  bool inside(const Eigen::Vector3d& p) const { return (p - centre).norm() <= radius; }
  double rms_distance(const std::vector<Eigen::Vector3d>& x) const {
    double s = 0;
    for (const auto& p : x) s += std::pow((p - centre).norm() - radius, 2);
    return std::sqrt(s / double(x.size()));
  }
};

// Signed distance to an axis-aligned box [lo, hi] (negative inside).
inline double box_sdf(const Eigen::Vector3d& p, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const Eigen::Vector3d c = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
  const Eigen::Vector3d q = (p - c).cwiseAbs() - h;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

// A union of boxes (in voxel-corner coordinates, i.e. voxel k spans [k − ½, k + ½]).
struct Boxes {
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> boxes;
  bool inside(const Eigen::Vector3d& p) const { return sdf(p) < 0; }
  double sdf(const Eigen::Vector3d& p) const {
    double d = 1e300;
    for (const auto& [lo, hi] : boxes) d = std::min(d, box_sdf(p, lo, hi));
    return d;
  }
  // Largest distance of a vertex from the true surface (one-sided Hausdorff, mesh → solid).
  double hausdorff(const std::vector<Eigen::Vector3d>& x) const {
    double h = 0;
    for (const auto& p : x) h = std::max(h, std::abs(sdf(p)));
    return h;
  }
};

// The mesh edges whose two triangles meet at a right angle (the solid's edges on a cuberille surface).
struct FeatureEdges {
  std::vector<std::pair<std::size_t, std::size_t>> face_pairs;
};

inline FeatureEdges right_angle_edges(const SurfaceMesh& m) {
  std::vector<std::array<int64_t, 3>> e;  // (min vertex, max vertex, face)
  for (std::size_t f = 0; f < m.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      int64_t a = m.triangles[f][k], b = m.triangles[f][(k + 1) % 3];
      e.push_back({std::min(a, b), std::max(a, b), int64_t(f)});
    }
  std::sort(e.begin(), e.end());
  auto normal = [&](std::size_t f) {
    const auto& t = m.triangles[f];
    return Eigen::Vector3d((m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]])).normalized();
  };
  FeatureEdges out;
  for (std::size_t i = 0; i + 1 < e.size(); ++i) {
    if (e[i][0] != e[i + 1][0] || e[i][1] != e[i + 1][1]) continue;
    if (i + 2 < e.size() && e[i + 2][0] == e[i][0] && e[i + 2][1] == e[i][1]) continue;  // non-manifold
    const auto f = std::size_t(e[i][2]), g = std::size_t(e[i + 1][2]);
    if (std::abs(normal(f).dot(normal(g))) < 1e-9) out.face_pairs.push_back({f, g});
  }
  return out;
}

// Mean angle (degrees) between the normals of the two triangles at each feature edge: 90 on the sharp
// solid, → 0 as the edge is rounded off.
inline double mean_feature_angle(const SurfaceMesh& m, const FeatureEdges& fe) {
  auto normal = [&](std::size_t f) {
    const auto& t = m.triangles[f];
    return Eigen::Vector3d((m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]])).normalized();
  };
  double s = 0;
  for (const auto& [f, g] : fe.face_pairs) s += std::acos(std::clamp(normal(f).dot(normal(g)), -1.0, 1.0));
  return fe.face_pairs.empty() ? 0.0 : s / double(fe.face_pairs.size()) * 180.0 / M_PI;
}

}  // namespace hewmesh::test
