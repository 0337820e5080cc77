#include <hewmesh/error.h>
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/mesh/write_tet_mesh.h>

#include "cell_mesh_writer.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <map>
#include <ostream>
#include <vector>

namespace hewmesh::mesh {

TetMeshFormat tet_mesh_format(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".vtu") return TetMeshFormat::Vtu;
  if (ext == ".msh") return TetMeshFormat::Msh;
  if (ext == ".mesh") return TetMeshFormat::Medit;
  if (ext == ".inp") return TetMeshFormat::Abaqus;
  fail(ErrorKind::Unsupported, file.string() + ": unknown mesh extension '" + ext +
                                   "'; expected .vtu, .msh (Gmsh 4.1), .mesh (Medit) or .inp (Abaqus)");
}

const char* to_string(TetMeshFormat f) noexcept {
  switch (f) {
    case TetMeshFormat::Vtu: return "vtu";
    case TetMeshFormat::Msh: return "msh";
    case TetMeshFormat::Medit: return "medit";
    case TetMeshFormat::Abaqus: return "abaqus";
  }
  return "?";
}

void write_tet_mesh(const TetMesh& mesh, const std::filesystem::path& file) {
  write_tet_mesh(mesh, file, tet_mesh_format(file));
}

void write_tet_mesh(const TetMesh& mesh, const std::filesystem::path& file, TetMeshFormat format) {
  if (mesh.materials.size() != mesh.tets.size())
    fail(ErrorKind::InvalidInput, file.string() + ": tet mesh has " + std::to_string(mesh.tets.size()) +
                                      " tets but " + std::to_string(mesh.materials.size()) + " materials");
  io::write_atomic(file, [&](std::ostream& os) {
    detail::write_cells(detail::CellMeshView<4>{detail::kTetShape, mesh.vertices, mesh.tets, mesh.materials}, format, os);
  });
}

}  // namespace hewmesh::mesh
