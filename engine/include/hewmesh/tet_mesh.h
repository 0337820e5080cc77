// TetMesh: a multi-material tetrahedral mesh in world coordinates (millimetres).
//
// vertices: #V points. tets: #T × 4 vertex indices (0-based), positively oriented: the signed volume
// (b−a)·((c−a)×(d−a))/6 is > 0, which is VTK's, Gmsh's and Medit's convention for a tetrahedron.
// materials: #T labels (the LabelVolume label each tet was cut from; 0 is background). Later stages
// (interface smoothing, quality improvement, hex meshing beside it) keep these three arrays in step; a
// vertex's role (interior, interface, boundary) is derived from the tets, never stored.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace hewmesh {

struct TetMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int32_t, 4>> tets;
  std::vector<uint16_t> materials;  // one per tet

  std::size_t vertex_count() const { return vertices.size(); }
  std::size_t tet_count() const { return tets.size(); }
  // The distinct materials present, ascending.
  std::vector<uint16_t> material_list() const;
};

// Local faces of a tet, ordered so that each face's normal (right-hand rule) points out of a
// positively oriented tet. Face i is opposite vertex i.
inline constexpr std::array<std::array<int, 3>, 4> kTetFaces{{{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}}};
// Local edges of a tet.
inline constexpr std::array<std::array<int, 2>, 6> kTetEdges{{{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}}};

}  // namespace hewmesh
