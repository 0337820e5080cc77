#include <Eigen/Geometry>
#include <hewmesh/flow/smooth_interfaces.h>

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
  struct Side {
    std::array<int32_t, 3> face;  // oriented out of its tet
    uint16_t material;
    int count = 0;
    std::array<int32_t, 3> other_face{};
    uint16_t other_material = 0;
  };
  auto key = [](std::array<int32_t, 3> f) {
    std::sort(f.begin(), f.end());
    return f;
  };
  struct Hash {
    std::size_t operator()(const std::array<int32_t, 3>& k) const {
      return std::hash<int64_t>()((int64_t(k[0]) * 73856093) ^ (int64_t(k[1]) * 19349663) ^ (int64_t(k[2]) * 83492791));
    }
  };
  std::unordered_map<std::array<int32_t, 3>, Side, Hash> faces;
  faces.reserve(m.tets.size() * 2);
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (const auto& lf : kTetFaces) {
      const std::array<int32_t, 3> f{m.tets[t][lf[0]], m.tets[t][lf[1]], m.tets[t][lf[2]]};
      Side& s = faces[key(f)];
      if (s.count++ == 0) s.face = f, s.material = m.materials[t];
      else s.other_face = f, s.other_material = m.materials[t];
    }
  InterfaceSurface out;
  std::unordered_map<int32_t, int32_t> index;
  auto vertex = [&](int32_t v) {
    auto [it, inserted] = index.try_emplace(v, static_cast<int32_t>(out.tet_vertex.size()));
    if (inserted) {
      out.tet_vertex.push_back(v);
      out.surface.vertices.push_back(m.vertices[static_cast<std::size_t>(v)]);
    }
    return it->second;
  };
  // Deterministic order: sort the interface faces by their key.
  std::vector<const std::pair<const std::array<int32_t, 3>, Side>*> list;
  for (const auto& kv : faces) list.push_back(&kv);
  std::sort(list.begin(), list.end(), [](auto* a, auto* b) { return a->first < b->first; });
  for (const auto* kv : list) {
    const Side& s = kv->second;
    std::array<int32_t, 3> f;
    std::array<uint16_t, 2> pair;
    if (s.count == 1) {
      if (s.material == 0) continue;
      f = s.face, pair = {s.material, 0};
    } else {
      if (s.material == s.other_material) continue;
      const bool first_inside = s.material > s.other_material;
      f = first_inside ? s.face : s.other_face;
      pair = {std::max(s.material, s.other_material), std::min(s.material, s.other_material)};
    }
    out.surface.triangles.push_back({vertex(f[0]), vertex(f[1]), vertex(f[2])});
    out.surface.materials.push_back(pair);
  }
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
  {
    TetMesh in = m;
    in.vertices = input;
    for (std::size_t t = 0; t < m.tets.size(); ++t) floor0[t] = p.min_volume_fraction * std::max(tet_volume(in, t), 0.0);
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
