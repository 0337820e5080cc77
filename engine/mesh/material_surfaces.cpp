#include <hewmesh/core/face_matching.h>
#include <hewmesh/error.h>
#include <hewmesh/mesh/material_surfaces.h>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <map>
#include <ostream>

namespace hewmesh::mesh {

std::vector<MaterialSurface> material_surfaces(const TetMesh& m) {
  const std::size_t nv = m.vertices.size();
  std::map<uint16_t, MaterialSurface> out;
  std::map<uint16_t, std::vector<int32_t>> local;  // material -> global vertex -> local index
  auto add = [&](uint32_t tf) {
    const uint16_t mat = m.materials[tf / 4];
    auto& s = out[mat];
    s.material = mat;
    auto& map = local[mat];
    if (map.empty()) map.assign(nv, -1);
    std::array<int32_t, 3> tri{};
    const auto& lf = kTetFaces[tf % 4];
    for (std::size_t k = 0; k < 3; ++k) {
      const int32_t g = m.tets[tf / 4][static_cast<std::size_t>(lf[k])];
      int32_t& l = map[static_cast<std::size_t>(g)];
      if (l < 0) l = static_cast<int32_t>(s.vertices.size()), s.vertices.push_back(m.vertices[static_cast<std::size_t>(g)]);
      tri[k] = l;
    }
    s.triangles.push_back(tri);
  };
  // A face is on material k's surface when no other tet of k shares it (the boundary, or an interface).
  core::match_face_groups<3>(nv, m.tets, kTetFaces, [&](const core::FaceGroup<3>& g) {
    for (std::size_t k = 0; k < g.size(); ++k) {
      bool shared_same = false;
      for (std::size_t o = 0; o < g.size(); ++o)
        shared_same = shared_same || (o != k && m.materials[static_cast<std::size_t>(g[o] / 4)] ==
                                                    m.materials[static_cast<std::size_t>(g[k] / 4)]);
      if (!shared_same) add(static_cast<uint32_t>(g[k]));
    }
  });
  std::vector<MaterialSurface> result;
  for (auto& [mat, s] : out) result.push_back(std::move(s));
  return result;
}

}  // namespace hewmesh::mesh
