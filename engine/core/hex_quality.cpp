#include <hewmesh/error.h>
#include <hewmesh/core/hex_quality.h>
#include <hewmesh/core/material_volumes.h>

#include "parallel.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

namespace hewmesh::core {

HexPoints hex_points(const HexMesh& mesh, std::size_t hex) {
  HexPoints x;
  for (int i = 0; i < 8; ++i) x[static_cast<std::size_t>(i)] = mesh.vertices[static_cast<std::size_t>(mesh.hexes[hex][static_cast<std::size_t>(i)])];
  return x;
}

Eigen::Matrix3d corner_jacobian(const HexPoints& x, int corner) {
  const auto& n = kHexCornerEdges[static_cast<std::size_t>(corner)];
  const Eigen::Vector3d& o = x[static_cast<std::size_t>(corner)];
  Eigen::Matrix3d J;
  for (int k = 0; k < 3; ++k) J.col(k) = x[static_cast<std::size_t>(n[static_cast<std::size_t>(k)])] - o;
  return J;
}

double corner_scaled_jacobian(const HexPoints& x, int corner) {
  const Eigen::Matrix3d J = corner_jacobian(x, corner);
  const double l = J.col(0).norm() * J.col(1).norm() * J.col(2).norm();
  if (!(l > 0)) return 0.0;
  return std::clamp(J.determinant() / l, -1.0, 1.0);
}

double corner_condition(const HexPoints& x, int corner) {
  const Eigen::Matrix3d J = corner_jacobian(x, corner);
  const double det = J.determinant();
  if (!(det > 0)) return std::numeric_limits<double>::infinity();
  // ‖J⁻¹‖_F = ‖adj J‖_F / det; the adjugate's rows are cross products of J's columns.
  const double adj = std::sqrt(J.col(1).cross(J.col(2)).squaredNorm() + J.col(2).cross(J.col(0)).squaredNorm() +
                               J.col(0).cross(J.col(1)).squaredNorm());
  return J.norm() * adj / det / 3.0;
}

double hex_scaled_jacobian(const HexPoints& x) {
  double q = 1.0;
  for (int c = 0; c < 8; ++c) q = std::min(q, corner_scaled_jacobian(x, c));
  return q;
}

double hex_condition(const HexPoints& x) {
  double q = 1.0;
  for (int c = 0; c < 8; ++c) q = std::max(q, corner_condition(x, c));
  return q;
}

double hex_min_jacobian(const HexPoints& x) {
  double q = std::numeric_limits<double>::infinity();
  for (int c = 0; c < 8; ++c) q = std::min(q, corner_jacobian(x, c).determinant());
  return q;
}

double hex_volume(const HexPoints& x) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : x) centre += p;
  centre /= 8.0;
  double v = 0;
  for (const auto& f : kHexFaces) {
    Eigen::Vector3d fc = Eigen::Vector3d::Zero();
    for (int k : f) fc += x[static_cast<std::size_t>(k)];
    fc /= 4.0;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d a = x[static_cast<std::size_t>(f[static_cast<std::size_t>(k)])] - centre;
      const Eigen::Vector3d b = x[static_cast<std::size_t>(f[static_cast<std::size_t>((k + 1) % 4)])] - centre;
      v += (fc - centre).dot(a.cross(b)) / 6.0;
    }
  }
  return v;
}

HexQualityReport measure_hex_quality(const HexMesh& mesh, const HexQualityParams& params) {
  HEWMESH_ASSERT(mesh.materials.size() == mesh.hexes.size(), "hex mesh material array size");
  HEWMESH_ASSERT(params.histogram_bins >= 1, "histogram_bins must be positive");
  HexQualityReport r;
  r.vertices = static_cast<int64_t>(mesh.vertices.size());
  r.elements = static_cast<int64_t>(mesh.hexes.size());
  r.scaled_jacobian_histogram.assign(static_cast<std::size_t>(params.histogram_bins), 0);
  std::vector<double> volume(kMaterialSlots, 0.0);
  std::vector<int64_t> elements(kMaterialSlots, 0);
  double sj_sum = 0, cond_sum = 0;
  r.scaled_jacobian_min = mesh.hexes.empty() ? 0.0 : 1.0;
  r.condition_max = mesh.hexes.empty() ? 0.0 : 1.0;
  // Fixed chunks merged in order (parallel.h, material_volumes.h): the sums do not depend on the thread count.
  struct Part {
    int64_t inverted = 0;
    double sj_min = 1.0, cond_max = 1.0, sj_sum = 0, cond_sum = 0, volume = 0;
    std::vector<int64_t> histogram;
    MaterialSums materials;
  };
  core::detail::for_fixed_chunks<Part>(
      mesh.hexes.size(), 32768,
      [&](std::size_t b, std::size_t e, Part& p) {
        p.histogram.assign(static_cast<std::size_t>(params.histogram_bins), 0);
        for (std::size_t h = b; h < e; ++h) {
          for (int32_t v : mesh.hexes[h])
            HEWMESH_ASSERT(v >= 0 && static_cast<std::size_t>(v) < mesh.vertices.size(), "hex vertex index out of range");
          const HexPoints x = hex_points(mesh, h);
          const double sj = hex_scaled_jacobian(x), cond = hex_condition(x);
          if (hex_min_jacobian(x) <= 0) p.inverted++;
          p.sj_min = std::min(p.sj_min, sj);
          p.cond_max = std::max(p.cond_max, cond);
          p.sj_sum += sj;
          p.cond_sum += cond;
          const int bin = std::clamp(static_cast<int>(std::floor(sj * params.histogram_bins)), 0, params.histogram_bins - 1);
          p.histogram[static_cast<std::size_t>(bin)]++;
          const double vol = hex_volume(x);
          p.materials.add(mesh.materials[h], vol);
          p.volume += vol;
        }
      },
      [&](Part& p) {
        r.inverted += p.inverted;
        r.scaled_jacobian_min = std::min(r.scaled_jacobian_min, p.sj_min);
        r.condition_max = std::max(r.condition_max, p.cond_max);
        sj_sum += p.sj_sum;
        cond_sum += p.cond_sum;
        for (std::size_t k = 0; k < p.histogram.size(); ++k) r.scaled_jacobian_histogram[k] += p.histogram[k];
        p.materials.add_to(volume, &elements);
        r.volume += p.volume;
      });
  if (!mesh.hexes.empty()) {
    r.scaled_jacobian_mean = sj_sum / static_cast<double>(mesh.hexes.size());
    r.condition_mean = cond_sum / static_cast<double>(mesh.hexes.size());
  }
  for (std::size_t m = 0; m < kMaterialSlots; ++m)
    if (elements[m] > 0) r.materials.push_back({static_cast<uint16_t>(m), elements[m], volume[m]});
  return r;
}

}  // namespace hewmesh::core
