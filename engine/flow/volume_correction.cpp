#include <hewmesh/flow/gho_kernels.h>
#include <hewmesh/flow/volume_correction.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace hewmesh {

std::vector<double> volume_offsets(const std::map<uint16_t, double>& target, const std::map<uint16_t, double>& now,
                                   const std::vector<double>& G, const std::vector<std::array<uint16_t, 2>>& pairs,
                                   double* worst_out) {
  std::vector<uint16_t> mats;
  for (const auto& [mat, v] : target) mats.push_back(mat);
  const std::size_t np = pairs.size();
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(mats.size()), static_cast<Eigen::Index>(np));
  Eigen::VectorXd r(static_cast<Eigen::Index>(mats.size()));
  double worst = 0;
  for (std::size_t a = 0; a < mats.size(); ++a) {
    const double v0 = target.at(mats[a]);
    const auto it = now.find(mats[a]);
    const double v = it == now.end() ? 0.0 : it->second;
    r[static_cast<Eigen::Index>(a)] = v0 - v;
    if (v0 != 0) worst = std::max(worst, std::abs(v0 - v) / std::abs(v0));
    for (std::size_t p = 0; p < np; ++p) {
      const auto& pair = pairs[p];
      double s = (pair[0] == mats[a] ? 1.0 : 0.0) - (pair[1] == mats[a] ? 1.0 : 0.0);
      C(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(p)) = s * G[p];
    }
  }
  if (worst_out) *worst_out = worst;
  if (mats.empty() || np == 0) return std::vector<double>(np, 0.0);
  const Eigen::VectorXd s = C.completeOrthogonalDecomposition().solve(r);
  return std::vector<double>(s.data(), s.data() + s.size());
}

double correct_volumes(std::vector<Eigen::Vector3d>& x, const SurfaceMesh& m, const SurfaceTopology& t,
                       const std::map<uint16_t, double>& target) {
  if (target.empty() || t.patch_pairs.empty()) return 0.0;
  return correct_volumes(x, m, t, target, gho_vertex_pass(x, m, t));
}

double correct_volumes(std::vector<Eigen::Vector3d>& x, const SurfaceMesh& m, const SurfaceTopology& t,
                       const std::map<uint16_t, double>& target, const std::vector<GhoVertexGeometry>& geo) {
  if (target.empty() || t.patch_pairs.empty()) return 0.0;
  const std::map<uint16_t, double> now = material_volumes(m, x);
  std::vector<double> G(t.patch_pairs.size(), 0.0);
  for (std::size_t i = 0; i < x.size(); ++i)
    if (t.free[i]) G[static_cast<std::size_t>(t.patch[i])] += geo[i].mass;
  double worst = 0;
  const std::vector<double> s = volume_offsets(target, now, G, t.patch_pairs, &worst);
  for (std::size_t i = 0; i < x.size(); ++i)
    if (t.free[i]) x[i] += s[static_cast<std::size_t>(t.patch[i])] * geo[i].normal;
  return worst;
}

}  // namespace hewmesh
