#include <Eigen/Geometry>
#include <hewmesh/flow/smooth_interfaces.h>

#include "face_matching.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace hewmesh {

using Eigen::Vector3d;

double tet_volume(const TetMesh& m, std::size_t t) {
  const auto& q = m.tets[t];
  const Vector3d& a = m.vertices[static_cast<std::size_t>(q[0])];
  return (m.vertices[static_cast<std::size_t>(q[1])] - a)
             .dot((m.vertices[static_cast<std::size_t>(q[2])] - a).cross(m.vertices[static_cast<std::size_t>(q[3])] - a)) /
         6.0;
}

std::map<uint16_t, double> tet_material_volumes(const TetMesh& m) {
  std::map<uint16_t, double> v;
  for (std::size_t t = 0; t < m.tets.size(); ++t) v[m.materials[t]] += tet_volume(m, t);
  return v;
}

double SmoothInterfacesReport::max_relative_volume_change() const {
  double w = 0;
  for (const auto& [mat, v0] : volume_before)
    if (v0 != 0 && volume_after.count(mat)) w = std::max(w, std::abs(volume_after.at(mat) - v0) / std::abs(v0));
  return w;
}

InterfaceSurface extract_interfaces(const TetMesh& m) {
  InterfaceSurface out;
  std::vector<int32_t> index(m.vertices.size(), -1);
  auto vertex = [&](int32_t v) {
    int32_t& id = index[static_cast<std::size_t>(v)];
    if (id < 0) {
      id = static_cast<int32_t>(out.tet_vertex.size());
      out.tet_vertex.push_back(v);
      out.surface.vertices.push_back(m.vertices[static_cast<std::size_t>(v)]);
    }
    return id;
  };
  auto face_of = [&](int64_t id) {
    const auto t = static_cast<std::size_t>(id / 4);
    const auto& lf = kTetFaces[static_cast<std::size_t>(id % 4)];
    return std::array<int32_t, 3>{m.tets[t][lf[0]], m.tets[t][lf[1]], m.tets[t][lf[2]]};
  };
  // Deterministic order: the interface faces in ascending order of their sorted vertices.
  detail::match_faces<3>(m.vertices.size(), m.tets, kTetFaces, [&](int64_t first, int64_t second) {
    const uint16_t mat = m.materials[static_cast<std::size_t>(first / 4)];
    std::array<int32_t, 3> f;
    std::array<uint16_t, 2> pair;
    if (second < 0) {
      if (mat == 0) return;
      f = face_of(first), pair = {mat, 0};
    } else {
      const uint16_t other = m.materials[static_cast<std::size_t>(second / 4)];
      if (mat == other) return;
      f = face_of(mat > other ? first : second);
      pair = {std::max(mat, other), std::min(mat, other)};
    }
    out.surface.triangles.push_back({vertex(f[0]), vertex(f[1]), vertex(f[2])});
    out.surface.materials.push_back(pair);
  });
  return out;
}

namespace {

// Vertex → incident tets and vertex → edge neighbours (CSR).
struct TetAdjacency {
  std::vector<int32_t> vt_offset, vt, vv_offset, vv;
};

TetAdjacency tet_adjacency(const TetMesh& m) {
  TetAdjacency a;
  const std::size_t nv = m.vertices.size();
  a.vt_offset.assign(nv + 1, 0);
  for (const auto& t : m.tets)
    for (int32_t v : t) ++a.vt_offset[static_cast<std::size_t>(v) + 1];
  for (std::size_t i = 0; i < nv; ++i) a.vt_offset[i + 1] += a.vt_offset[i];
  a.vt.resize(static_cast<std::size_t>(a.vt_offset[nv]));
  std::vector<int32_t> fill(a.vt_offset.begin(), a.vt_offset.end() - 1);
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (int32_t v : m.tets[t]) a.vt[static_cast<std::size_t>(fill[static_cast<std::size_t>(v)]++)] = static_cast<int32_t>(t);
  a.vv_offset.assign(nv + 1, 0);
  std::vector<int32_t> ring;
  for (std::size_t i = 0; i < nv; ++i) {
    ring.clear();
    for (int32_t k = a.vt_offset[i]; k < a.vt_offset[i + 1]; ++k)
      for (int32_t v : m.tets[static_cast<std::size_t>(a.vt[static_cast<std::size_t>(k)])])
        if (v != int32_t(i)) ring.push_back(v);
    std::sort(ring.begin(), ring.end());
    ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
    a.vv.insert(a.vv.end(), ring.begin(), ring.end());
    a.vv_offset[i + 1] = static_cast<int32_t>(a.vv.size());
  }
  return a;
}

// Would placing vertex i at p keep every incident tet above its floor?
bool acceptable(TetMesh& m, const TetAdjacency& a, std::size_t i, const Vector3d& p, const std::vector<double>& floor) {
  const Vector3d old = m.vertices[i];
  m.vertices[i] = p;
  bool ok = true;
  for (int32_t k = a.vt_offset[i]; k < a.vt_offset[i + 1] && ok; ++k) {
    const auto t = static_cast<std::size_t>(a.vt[static_cast<std::size_t>(k)]);
    ok = tet_volume(m, t) > floor[t];
  }
  m.vertices[i] = old;
  return ok;
}

}  // namespace

void relax_interior(TetMesh& m, const std::vector<Vector3d>& input, const std::vector<uint8_t>& on_surface,
                    const SmoothInterfacesParams& p, SmoothInterfacesReport& r) {
  const TetAdjacency a = tet_adjacency(m);
  const std::size_t nv = m.vertices.size();
  std::vector<double> floor0(m.tets.size());
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    const auto& q = m.tets[t];
    const Vector3d& o = input[static_cast<std::size_t>(q[0])];
    const double v0 = (input[static_cast<std::size_t>(q[1])] - o)
                          .dot((input[static_cast<std::size_t>(q[2])] - o).cross(input[static_cast<std::size_t>(q[3])] - o)) /
                      6.0;
    floor0[t] = p.min_volume_fraction * std::max(v0, 0.0);
  }
  std::vector<double> floor(m.tets.size());
  for (int sweep = 0; sweep < p.relax_sweeps; ++sweep)
    for (std::size_t i = 0; i < nv; ++i) {
      if (on_surface[i] || a.vv_offset[i + 1] == a.vv_offset[i]) continue;
      Vector3d c = Vector3d::Zero();
      for (int32_t k = a.vv_offset[i]; k < a.vv_offset[i + 1]; ++k) c += m.vertices[static_cast<std::size_t>(a.vv[static_cast<std::size_t>(k)])];
      c /= double(a.vv_offset[i + 1] - a.vv_offset[i]);
      for (int32_t k = a.vt_offset[i]; k < a.vt_offset[i + 1]; ++k) {
        const auto t = static_cast<std::size_t>(a.vt[static_cast<std::size_t>(k)]);
        floor[t] = std::min(tet_volume(m, t), floor0[t]);
      }
      Vector3d d = c - m.vertices[i];
      bool moved = false;
      for (int h = 0; h < 5 && !moved; ++h, d *= 0.5)
        if (acceptable(m, a, i, m.vertices[i] + d, floor)) m.vertices[i] += d, moved = true;
      ++(moved ? r.interior_moves : r.interior_rejected);
    }
  // Surface vertices of tets that are still inverted go back towards their input positions.
  std::vector<double> zero(m.tets.size(), 0.0);
  for (int pass = 0; pass < 4; ++pass)
    for (std::size_t t = 0; t < m.tets.size(); ++t) {
      if (tet_volume(m, t) > 0) continue;
      for (int32_t v : m.tets[t]) {
        const auto i = static_cast<std::size_t>(v);
        if (!on_surface[i]) continue;
        Vector3d d = m.vertices[i] - input[i];
        for (int h = 0; h < 8; ++h) {
          d *= 0.5;
          if (acceptable(m, a, i, input[i] + d, zero)) {
            m.vertices[i] = input[i] + d;
            ++r.pulled_back;
            break;
          }
        }
      }
    }
  r.inverted = 0;
  for (std::size_t t = 0; t < m.tets.size(); ++t) r.inverted += tet_volume(m, t) <= 0;
}

SmoothInterfacesReport smooth_interfaces(TetMesh& mesh, const SmoothInterfacesParams& params) {
  return smooth_interfaces_with(mesh, params, [](SurfaceMesh& s, const GhoFlowParams& fp) { return smooth_surface(s, fp); });
}

}  // namespace hewmesh
