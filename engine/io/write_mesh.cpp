#include <hewmesh/error.h>
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/io/mesh_io.h>

#include "cell_mesh_writer.h"

#include <algorithm>
#include <cctype>
#include <ostream>
#include <string>

namespace hewmesh::io {

MeshFormat mesh_format(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".vtu") return MeshFormat::Vtu;
  if (ext == ".msh") return MeshFormat::Gmsh41;
  if (ext == ".mesh") return MeshFormat::Medit;
  if (ext == ".inp") return MeshFormat::Abaqus;
  fail(ErrorKind::Unsupported, file.string() + ": unknown mesh extension '" + ext +
                                   "'; expected .vtu, .msh (Gmsh 4.1), .mesh (Medit) or .inp (Abaqus)");
}

const char* to_string(MeshFormat f) noexcept {
  switch (f) {
    case MeshFormat::Vtu: return "vtu";
    case MeshFormat::Gmsh41: return "msh";
    case MeshFormat::Medit: return "medit";
    case MeshFormat::Abaqus: return "abaqus";
  }
  return "?";
}

MeshTags parse_mesh_tags(std::string_view s) {
  if (s == "labels") return MeshTags::Labels;
  if (s == "simnibs") return MeshTags::SimNIBS;
  fail(ErrorKind::InvalidInput, "--tags " + std::string(s) + ": expected labels or simnibs");
}

GmshVersion parse_gmsh_version(std::string_view s) {
  if (s == "4.1") return GmshVersion::V41;
  if (s == "2.2") return GmshVersion::V22;
  fail(ErrorKind::InvalidInput, "--msh-version " + std::string(s) + ": expected 4.1 or 2.2");
}

void write_tet_mesh(const TetMesh& mesh, const std::filesystem::path& file) {
  write_tet_mesh(mesh, file, mesh_format(file), MeshWriteOptions{});
}

void write_tet_mesh(const TetMesh& mesh, const std::filesystem::path& file, MeshFormat format) {
  write_tet_mesh(mesh, file, format, MeshWriteOptions{});
}

void write_tet_mesh(const TetMesh& mesh, const std::filesystem::path& file, const MeshWriteOptions& options) {
  write_tet_mesh(mesh, file, mesh_format(file), options);
}

void write_tet_mesh(const TetMesh& mesh, const std::filesystem::path& file, MeshFormat format,
                    const MeshWriteOptions& options) {
  if (mesh.materials.size() != mesh.tets.size())
    fail(ErrorKind::InvalidInput, file.string() + ": tet mesh has " + std::to_string(mesh.tets.size()) +
                                      " tets but " + std::to_string(mesh.materials.size()) + " materials");
  write_atomic(file, [&](std::ostream& os) {
    detail::write_cells(detail::CellMeshView<4>{detail::kTetShape, mesh.vertices, mesh.tets, mesh.materials}, format,
                        options, file.string(), os);
  });
}

void write_hex_mesh(const HexMesh& mesh, const std::filesystem::path& file) {
  write_hex_mesh(mesh, file, mesh_format(file), MeshWriteOptions{});
}

void write_hex_mesh(const HexMesh& mesh, const std::filesystem::path& file, MeshFormat format) {
  write_hex_mesh(mesh, file, format, MeshWriteOptions{});
}

void write_hex_mesh(const HexMesh& mesh, const std::filesystem::path& file, const MeshWriteOptions& options) {
  write_hex_mesh(mesh, file, mesh_format(file), options);
}

void write_hex_mesh(const HexMesh& mesh, const std::filesystem::path& file, MeshFormat format,
                    const MeshWriteOptions& options) {
  if (mesh.materials.size() != mesh.hexes.size())
    fail(ErrorKind::InvalidInput, file.string() + ": hex mesh has " + std::to_string(mesh.hexes.size()) +
                                      " hexes but " + std::to_string(mesh.materials.size()) + " materials");
  write_atomic(file, [&](std::ostream& os) {
    detail::write_cells(detail::CellMeshView<8>{detail::kHexShape, mesh.vertices, mesh.hexes, mesh.materials}, format,
                        options, file.string(), os);
  });
}

}  // namespace hewmesh::io
