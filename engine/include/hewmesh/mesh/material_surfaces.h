// material_surfaces: the closed boundary surface of each material of a tet mesh — the faces of its tets
// that lie on the mesh boundary or on an interface with another material — oriented outwards (normal
// (b−a)×(c−a) out of the material), each over its own compact vertex array (world mm). An interface
// face appears in both materials' surfaces with opposite orientations. write_surface writes one as
// binary STL (.stl), binary little-endian PLY (.ply) or Wavefront OBJ (.obj), atomically.
#pragma once
#include <hewmesh/tet_mesh.h>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace hewmesh::mesh {

struct MaterialSurface {
  uint16_t material = 0;
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int32_t, 3>> triangles;
};

// One surface per material present, ascending material. Input: in-range indices (check_tet_mesh).
std::vector<MaterialSurface> material_surfaces(const TetMesh& mesh);

// By extension: .stl, .ply, .obj. Throws Error(Unsupported) for another, Error(Io) on write failure.
void write_surface(const MaterialSurface& surface, const std::filesystem::path& file);

}  // namespace hewmesh::mesh
