#include <hewmesh/error.h>
#include <hewmesh/core/material_volumes.h>
#include <hewmesh/core/tet_quality.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>

namespace hewmesh::core {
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

namespace {
// Cosines of the angles between outward face normals at the six edges ab, ac, ad, bc, bd, cd (the
// interior dihedral angle is 180° − acos of it, so it grows with the cosine); 2 where a face is flat.
std::array<double, 6> normal_cosines(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                     const Eigen::Vector3d& d) {
  const std::array<Eigen::Vector3d, 4> p{a, b, c, d};
  std::array<Eigen::Vector3d, 4> n;
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& f = kTetFaces[i];
    n[i] = (p[static_cast<std::size_t>(f[1])] - p[static_cast<std::size_t>(f[0])])
               .cross(p[static_cast<std::size_t>(f[2])] - p[static_cast<std::size_t>(f[0])]);
  }
  // Edge (u, v) is shared by the faces opposite the two other vertices.
  static constexpr std::array<std::array<int, 2>, 6> kFacesAtEdge{{{2, 3}, {1, 3}, {1, 2}, {0, 3}, {0, 2}, {0, 1}}};
  std::array<double, 6> out{};
  for (std::size_t e = 0; e < 6; ++e) {
    const Eigen::Vector3d& ni = n[static_cast<std::size_t>(kFacesAtEdge[e][0])];
    const Eigen::Vector3d& nj = n[static_cast<std::size_t>(kFacesAtEdge[e][1])];
    const double len2 = ni.squaredNorm() * nj.squaredNorm();
    out[e] = len2 > 0 ? std::clamp(ni.dot(nj) / std::sqrt(len2), -1.0, 1.0) : 2.0;
  }
  return out;
}
double angle_of(double cosine) { return cosine > 1.5 ? 0.0 : 180.0 - std::acos(cosine) * 180.0 / kPi; }
}  // namespace

std::array<double, 6> dihedral_angles(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                      const Eigen::Vector3d& d) {
  const auto cs = normal_cosines(a, b, c, d);
  std::array<double, 6> out{};
  for (std::size_t e = 0; e < 6; ++e) out[e] = angle_of(cs[e]);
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
  const auto nv = static_cast<int64_t>(mesh.vertices.size());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    for (int32_t v : mesh.tets[t])
      if (v < 0 || v >= nv) fail(ErrorKind::InvalidInput, "tet " + std::to_string(t) + " has vertex index " +
                                                              std::to_string(v) + " out of range");
  // Fixed chunks measured in parallel, merged in order: the sums (volumes, mean) do not depend on the threads.
  struct Chunk {
    double dmin = std::numeric_limits<double>::infinity(), dmax = -std::numeric_limits<double>::infinity();
    double qmin = std::numeric_limits<double>::infinity(), qsum = 0, volume = 0;
    int64_t inverted = 0;
    MaterialSums per;
    std::vector<int64_t> hq, hmin, hmax;
  };
  constexpr std::size_t grain = 1 << 16;
  const std::size_t n = mesh.tets.size(), chunks = (n + grain - 1) / grain;
  std::vector<Chunk> parts(chunks);
  tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t k) {
    Chunk& c = parts[k];
    c.hq.assign(static_cast<std::size_t>(bins), 0);
    c.hmin.assign(static_cast<std::size_t>(bins), 0);
    c.hmax.assign(static_cast<std::size_t>(bins), 0);
    for (std::size_t t = k * grain; t < std::min(n, (k + 1) * grain); ++t) {
      const auto& tt = mesh.tets[t];
      const auto& a = mesh.vertices[static_cast<std::size_t>(tt[0])];
      const auto& b = mesh.vertices[static_cast<std::size_t>(tt[1])];
      const auto& cc = mesh.vertices[static_cast<std::size_t>(tt[2])];
      const auto& d = mesh.vertices[static_cast<std::size_t>(tt[3])];
      const double vol = signed_volume(a, b, cc, d);
      if (vol <= 0) ++c.inverted;
      // Dihedral angles grow with the normals' cosine: only the extremes need an acos. A flat face
      // (cosine 2) gives a 0° angle, the minimum.
      const auto cs = normal_cosines(a, b, cc, d);
      double cmin = 3, cmax = -3;
      bool flat = false;
      for (double x : cs) {
        if (x > 1.5) flat = true;
        else cmin = std::min(cmin, x), cmax = std::max(cmax, x);
      }
      const double lo = flat ? 0.0 : angle_of(cmin);
      const double hi = cmax < -2 ? 0.0 : angle_of(cmax);
      c.dmin = std::min(c.dmin, lo);
      c.dmax = std::max(c.dmax, hi);
      const double q = joe_liu(a, b, cc, d);
      c.qmin = std::min(c.qmin, q);
      c.qsum += q;
      c.volume += vol;
      c.per.add(mesh.materials[t], vol);
      c.hq[static_cast<std::size_t>(bin_of(q, 0, 1, bins))]++;
      c.hmin[static_cast<std::size_t>(bin_of(lo, 0, 90, bins))]++;
      c.hmax[static_cast<std::size_t>(bin_of(hi, 90, 180, bins))]++;
    }
  });
  double dmin = std::numeric_limits<double>::infinity(), dmax = -dmin, qmin = dmin, qsum = 0;
  std::vector<double> volume(kMaterialSlots, 0.0);
  std::vector<int64_t> elements(kMaterialSlots, 0);
  for (const Chunk& c : parts) {
    dmin = std::min(dmin, c.dmin);
    dmax = std::max(dmax, c.dmax);
    qmin = std::min(qmin, c.qmin);
    qsum += c.qsum;
    r.volume += c.volume;
    r.inverted += c.inverted;
    c.per.add_to(volume, &elements);
    for (std::size_t i = 0; i < static_cast<std::size_t>(bins); ++i) {
      r.joe_liu_histogram[i] += c.hq[i];
      r.dihedral_min_histogram[i] += c.hmin[i];
      r.dihedral_max_histogram[i] += c.hmax[i];
    }
  }
  r.dihedral_min = dmin;
  r.dihedral_max = dmax;
  r.joe_liu_min = qmin;
  r.joe_liu_mean = qsum / static_cast<double>(mesh.tets.size());
  for (std::size_t m = 0; m < kMaterialSlots; ++m)
    if (elements[m] > 0) r.materials.push_back({static_cast<uint16_t>(m), elements[m], volume[m]});
  return r;
}

}  // namespace hewmesh::core
