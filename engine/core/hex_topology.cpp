#include <hewmesh/error.h>
#include <hewmesh/core/face_matching.h>
#include <hewmesh/core/hex_topology.h>

#include "parallel.h"

namespace hewmesh::core {

std::vector<int64_t> hex_face_neighbours(const HexMesh& mesh) {
  std::vector<int64_t> nb(6 * mesh.hexes.size(), kBoundaryFace);
  // Buckets are independent (a face's partners share its smallest vertex) and each face is written by its
  // own bucket only, so they run in parallel.
  core::match_face_groups<4>(
      mesh.vertices.size(), mesh.hexes, kHexFaces,
      [&](const FaceGroup<4>& g) {
        if (g.size() == 2) {
          nb[static_cast<std::size_t>(g[0])] = g[1];
          nb[static_cast<std::size_t>(g[1])] = g[0];
        } else if (g.size() > 2) {
          for (std::size_t i = 0; i < g.size(); ++i) nb[static_cast<std::size_t>(g[i])] = kOvershared;
        }
      },
      [](std::size_t n, const auto& f) { detail::for_each_index(n, f); });
  return nb;
}

int64_t count_doublets(const HexMesh& mesh, const std::vector<int64_t>& neighbour) {
  HEWMESH_ASSERT(neighbour.size() == 6 * mesh.hexes.size(), "face neighbours do not match the mesh");
  int64_t n = 0;
  for (std::size_t h = 0; h < mesh.hexes.size(); ++h) {
    int on = 0;
    for (int f = 0; f < 6; ++f) on += is_material_boundary(mesh, neighbour, static_cast<int64_t>(6 * h) + f);
    n += on >= 2;
  }
  return n;
}

}  // namespace hewmesh::core
