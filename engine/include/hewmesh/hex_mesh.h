// HexMesh: a multi-material hexahedral mesh in world coordinates (millimetres).
//
// vertices: #V points. hexes: #H × 8 vertex indices (0-based) in VTK order: 0-1-2-3 is one quad, ordered
// so that its right-hand normal points towards the opposite quad 4-5-6-7, and vertex i+4 is joined to
// vertex i by an edge. Every corner Jacobian (the determinant of the corner's three edge vectors taken in
// kHexCornerEdges order) is > 0, which is VTK's, Gmsh's, Medit's and Abaqus' (C3D8) orientation.
// materials: #H labels (the LabelVolume label each hex was made from; 0 is background). Later stages
// (pillowing, smoothing) keep these three arrays in step; a vertex's role (interior, interface,
// boundary) is derived from the hexes, never stored.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace hewmesh {

struct HexMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int32_t, 8>> hexes;
  std::vector<uint16_t> materials;  // one per hex

  std::size_t vertex_count() const { return vertices.size(); }
  std::size_t hex_count() const { return hexes.size(); }
  // The distinct materials present, ascending.
  std::vector<uint16_t> material_list() const;
};

// Local faces of a hex, each ordered so that its right-hand normal points out of a positive hex.
inline constexpr std::array<std::array<int, 4>, 6> kHexFaces{
    {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}}};
// Local edges of a hex.
inline constexpr std::array<std::array<int, 2>, 12> kHexEdges{
    {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6}, {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}}};
// For corner i, its three edge neighbours (a, b, c) with det[x_a − x_i, x_b − x_i, x_c − x_i] > 0 on a
// positive hex (Verdict's corner order).
inline constexpr std::array<std::array<int, 3>, 8> kHexCornerEdges{
    {{1, 3, 4}, {2, 0, 5}, {3, 1, 6}, {0, 2, 7}, {7, 5, 0}, {4, 6, 1}, {5, 7, 2}, {6, 4, 3}}};

}  // namespace hewmesh
