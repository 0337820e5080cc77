#include <hewmesh/flow/gho_kernels.h>
#include <hewmesh/flow/volume_correction.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace hewmesh {

double correct_volumes(std::vector<Eigen::Vector3d>& x, const SurfaceMesh& m, const SurfaceTopology& t,
                       const std::map<uint16_t, double>& target) {
  if (target.empty() || t.patch_pairs.empty()) return 0.0;
  const std::map<uint16_t, double> now = material_volumes(m, x);
  std::vector<uint16_t> mats;
  for (const auto& [mat, v] : target) mats.push_back(mat);
  const std::size_t np = t.patch_pairs.size();
  std::vector<Eigen::Vector3d> normal(x.size(), Eigen::Vector3d::Zero());
  Eigen::VectorXd G = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(np));
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!t.free[i]) continue;
    const GhoVertexGeometry g = gho_vertex_geometry(x, m, t, i);
    normal[i] = g.normal;
    G[t.patch[i]] += g.mass;
  }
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
      const auto& pair = t.patch_pairs[p];
      double s = (pair[0] == mats[a] ? 1.0 : 0.0) - (pair[1] == mats[a] ? 1.0 : 0.0);
      C(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(p)) = s * G[static_cast<Eigen::Index>(p)];
    }
  }
  const Eigen::VectorXd s = C.completeOrthogonalDecomposition().solve(r);
  for (std::size_t i = 0; i < x.size(); ++i)
    if (t.free[i]) x[i] += s[t.patch[i]] * normal[i];
  return worst;
}

}  // namespace hewmesh
