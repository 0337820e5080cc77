// read_tet_mesh: reads a tetrahedral mesh back for `hewmesh quality` and `hewmesh check`.
//   .vtu   VTK XML UnstructuredGrid with inline binary (base64) or ascii DataArrays, header_type UInt32
//          or UInt64, no compression (what write_tet_mesh and meshio's default write); cells must all be
//          VTK_TETRA (10); materials from the cell array `material` (else `medit:ref`, `gmsh:physical`,
//          else 0).
//   .mesh  Medit ASCII (Vertices, Tetrahedra with references = materials; other sections skipped).
// Throws Error(InvalidInput) naming the file and what was wrong, Error(Unsupported) for other formats
// or encodings (appended data, compression), Error(Io) when the file cannot be read.
#pragma once
#include <hewmesh/tet_mesh.h>

#include <filesystem>

namespace hewmesh::mesh {

TetMesh read_tet_mesh(const std::filesystem::path& file);

}  // namespace hewmesh::mesh
