#include <hewmesh/error.h>
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/io/hex_mesh_io.h>

#include <algorithm>
#include <cctype>
#include <ostream>

#include "../mesh/cell_mesh_writer.h"

namespace hewmesh::io {

HexMeshFormat hex_mesh_format_of(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".vtu") return HexMeshFormat::Vtu;
  if (ext == ".msh") return HexMeshFormat::Gmsh41;
  if (ext == ".mesh") return HexMeshFormat::Medit;
  if (ext == ".inp") return HexMeshFormat::Abaqus;
  fail(ErrorKind::InvalidInput, file.string() + ": unknown mesh format '" + ext +
                                    "'; expected .vtu (VTK), .msh (Gmsh 4.1), .mesh (Medit) or .inp (Abaqus)");
}

void write_hex_mesh(const HexMesh& mesh, const std::filesystem::path& file) {
  write_hex_mesh(mesh, file, hex_mesh_format_of(file));
}

void write_hex_mesh(const HexMesh& mesh, const std::filesystem::path& file, HexMeshFormat format) {
  HEWMESH_ASSERT(mesh.materials.size() == mesh.hexes.size(), "hex mesh material array size");
  const mesh::TetMeshFormat f = format == HexMeshFormat::Vtu      ? mesh::TetMeshFormat::Vtu
                                : format == HexMeshFormat::Gmsh41 ? mesh::TetMeshFormat::Msh
                                : format == HexMeshFormat::Medit  ? mesh::TetMeshFormat::Medit
                                                                  : mesh::TetMeshFormat::Abaqus;
  write_atomic(file, [&](std::ostream& o) {
    mesh::detail::write_cells(mesh::detail::CellMeshView<8>{mesh::detail::kHexShape, mesh.vertices, mesh.hexes, mesh.materials}, f, o);
  });
}

}  // namespace hewmesh::io
