// read_tet_mesh, read_hex_mesh: read a tetrahedral or hexahedral mesh back for `hewmesh quality` and
// `hewmesh check`.
//   .vtu   VTK XML UnstructuredGrid with inline binary (base64) or ascii DataArrays, header_type UInt32
//          or UInt64, no compression (what write_tet_mesh, io::write_hex_mesh and meshio's default
//          write); cells must all be VTK_TETRA (10) or all VTK_HEXAHEDRON (12); materials from the cell
//          array `material` (else `medit:ref`, `gmsh:physical`, else 0).
//   .mesh  Medit ASCII (Vertices, then Tetrahedra or Hexahedra with references = materials; other
//          sections skipped).
// Throws Error(InvalidInput) naming the file and what was wrong, Error(Unsupported) for other formats
// or encodings (appended data, compression), Error(Io) when the file cannot be read.
#pragma once
#include <hewmesh/hex_mesh.h>
#include <hewmesh/tet_mesh.h>

#include <filesystem>

namespace hewmesh::mesh {

TetMesh read_tet_mesh(const std::filesystem::path& file);
HexMesh read_hex_mesh(const std::filesystem::path& file);

// Either kind, as the file has it (a file without cells reads as an empty tet mesh).
struct VolumeMeshFile {
  bool hexahedral = false;
  TetMesh tets;
  HexMesh hexes;
};
VolumeMeshFile read_volume_mesh(const std::filesystem::path& file);

}  // namespace hewmesh::mesh
