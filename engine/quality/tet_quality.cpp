#include <hewmesh/error.h>
#include <hewmesh/quality/tet_quality.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace hewmesh::quality {
namespace {
constexpr double kPi = 3.14159265358979323846;

int bin_of(double x, double lo, double hi, int bins) {
  int b = static_cast<int>(std::floor((x - lo) / (hi - lo) * bins));
  return std::clamp(b, 0, bins - 1);
}
}  // namespace

double signed_volume(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                     const Eigen::Vector3d& d) {
  return (b - a).dot((c - a).cross(d - a)) / 6.0;
}

std::array<double, 6> dihedral_angles(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                      const Eigen::Vector3d& d) {
  // Outward face normals; the interior dihedral angle at the edge shared by faces i and j is
  // π − angle(n_i, n_j). Face i is opposite vertex i.
  const std::array<Eigen::Vector3d, 4> p{a, b, c, d};
  std::array<Eigen::Vector3d, 4> n;
  for (int i = 0; i < 4; ++i) {
    const auto& f = kTetFaces[static_cast<std::size_t>(i)];
    n[static_cast<std::size_t>(i)] = (p[f[1]] - p[f[0]]).cross(p[f[2]] - p[f[0]]);
  }
  std::array<double, 6> out{};
  for (std::size_t e = 0; e < 6; ++e) {
    // Edge (u, v) is shared by the faces opposite the two other vertices.
    const int u = kTetEdges[e][0], v = kTetEdges[e][1];
    int fi = -1, fj = -1;
    for (int k = 0; k < 4; ++k)
      if (k != u && k != v) (fi < 0 ? fi : fj) = k;
    const Eigen::Vector3d& ni = n[static_cast<std::size_t>(fi)];
    const Eigen::Vector3d& nj = n[static_cast<std::size_t>(fj)];
    const double len = ni.norm() * nj.norm();
    if (len <= 0) {
      out[e] = 0;
      continue;
    }
    const double cosang = std::clamp(ni.dot(nj) / len, -1.0, 1.0);
    out[e] = 180.0 - std::acos(cosang) * 180.0 / kPi;
  }
  return out;
}

double joe_liu(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, const Eigen::Vector3d& d) {
  const double s = (b - a).squaredNorm() + (c - a).squaredNorm() + (d - a).squaredNorm() + (c - b).squaredNorm() +
                   (d - b).squaredNorm() + (d - c).squaredNorm();
  if (s <= 0) return 0;
  const double k = 8.0 * std::pow(3.0, 2.5);
  return k * signed_volume(a, b, c, d) / std::pow(s, 1.5);
}

TetQualityReport measure_tet_quality(const TetMesh& mesh, const TetQualityParams& params) {
  if (mesh.materials.size() != mesh.tets.size())
    fail(ErrorKind::InvalidInput, "tet mesh has " + std::to_string(mesh.tets.size()) + " tets but " +
                                      std::to_string(mesh.materials.size()) + " material values");
  const int bins = std::max(1, params.histogram_bins);
  TetQualityReport r;
  r.vertices = static_cast<int64_t>(mesh.vertices.size());
  r.elements = static_cast<int64_t>(mesh.tets.size());
  r.joe_liu_histogram.assign(static_cast<std::size_t>(bins), 0);
  r.dihedral_min_histogram.assign(static_cast<std::size_t>(bins), 0);
  r.dihedral_max_histogram.assign(static_cast<std::size_t>(bins), 0);
  if (mesh.tets.empty()) return r;
  double dmin = std::numeric_limits<double>::infinity(), dmax = -dmin, qmin = dmin, qsum = 0;
  std::vector<MaterialVolume> per(65536);
  const auto nv = static_cast<int64_t>(mesh.vertices.size());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const auto& tt = mesh.tets[t];
    for (int32_t v : tt)
      if (v < 0 || v >= nv) fail(ErrorKind::InvalidInput, "tet " + std::to_string(t) + " has vertex index " +
                                                              std::to_string(v) + " out of range");
    const auto& a = mesh.vertices[static_cast<std::size_t>(tt[0])];
    const auto& b = mesh.vertices[static_cast<std::size_t>(tt[1])];
    const auto& c = mesh.vertices[static_cast<std::size_t>(tt[2])];
    const auto& d = mesh.vertices[static_cast<std::size_t>(tt[3])];
    const double vol = signed_volume(a, b, c, d);
    if (vol <= 0) ++r.inverted;
    const auto ang = dihedral_angles(a, b, c, d);
    const double lo = *std::min_element(ang.begin(), ang.end());
    const double hi = *std::max_element(ang.begin(), ang.end());
    dmin = std::min(dmin, lo);
    dmax = std::max(dmax, hi);
    const double q = joe_liu(a, b, c, d);
    qmin = std::min(qmin, q);
    qsum += q;
    r.volume += vol;
    auto& mv = per[mesh.materials[t]];
    mv.elements++;
    mv.volume += vol;
    r.joe_liu_histogram[static_cast<std::size_t>(bin_of(q, 0, 1, bins))]++;
    r.dihedral_min_histogram[static_cast<std::size_t>(bin_of(lo, 0, 90, bins))]++;
    r.dihedral_max_histogram[static_cast<std::size_t>(bin_of(hi, 90, 180, bins))]++;
  }
  r.dihedral_min = dmin;
  r.dihedral_max = dmax;
  r.joe_liu_min = qmin;
  r.joe_liu_mean = qsum / static_cast<double>(mesh.tets.size());
  for (std::size_t m = 0; m < per.size(); ++m)
    if (per[m].elements > 0) {
      per[m].material = static_cast<uint16_t>(m);
      r.materials.push_back(per[m]);
    }
  return r;
}

}  // namespace hewmesh::quality
