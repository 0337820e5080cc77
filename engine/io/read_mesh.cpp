// Mesh file reading: the format from the extension, one reader per format (read_vtu.cpp, read_msh.cpp,
// read_medit.cpp, read_abaqus.cpp) returning a checked CellTable, then the cells as tets or hexes.
#include <hewmesh/error.h>
#include <hewmesh/io/mesh_io.h>

#include "mesh_source.h"

namespace hewmesh::io {

namespace {

detail::CellTable read_cells(const std::filesystem::path& file) {
  const MeshFormat format = mesh_format(file);  // Unsupported for an unknown extension
  const detail::MeshSource src(file);
  switch (format) {
    case MeshFormat::Vtu: return detail::read_vtu(src);
    case MeshFormat::Gmsh41: return detail::read_msh(src);
    case MeshFormat::Medit: return detail::read_medit(src);
    case MeshFormat::Abaqus: return detail::read_abaqus(src);
  }
  fail(ErrorKind::Internal, "unknown mesh format");
}

template <std::size_t N>
void unflatten(const detail::CellTable& c, std::vector<std::array<int32_t, N>>& out) {
  out.resize(c.index.size() / N);
  for (std::size_t i = 0; i < out.size(); ++i)
    for (std::size_t k = 0; k < N; ++k) out[i][k] = c.index[N * i + k];
}

}  // namespace

VolumeMeshFile read_volume_mesh(const std::filesystem::path& file) {
  detail::CellTable c = read_cells(file);
  VolumeMeshFile out;
  out.hexahedral = c.nodes == 8 && c.cells() > 0;  // without cells: an empty tet mesh, whatever the sections said
  if (out.hexahedral) {
    out.hexes.vertices = std::move(c.vertices);
    unflatten(c, out.hexes.hexes);
    out.hexes.materials = std::move(c.materials);
  } else {
    out.tets.vertices = std::move(c.vertices);
    unflatten(c, out.tets.tets);
    out.tets.materials = std::move(c.materials);
  }
  return out;
}

TetMesh read_tet_mesh(const std::filesystem::path& file) {
  VolumeMeshFile m = read_volume_mesh(file);
  if (m.hexahedral) fail(ErrorKind::InvalidInput, file.string() + ": holds hexahedra; expected a tetrahedral mesh");
  return std::move(m.tets);
}

HexMesh read_hex_mesh(const std::filesystem::path& file) {
  VolumeMeshFile m = read_volume_mesh(file);
  if (!m.hexahedral && !m.tets.tets.empty())
    fail(ErrorKind::InvalidInput, file.string() + ": holds tetrahedra; expected a hexahedral mesh");
  return std::move(m.hexes);
}

}  // namespace hewmesh::io
