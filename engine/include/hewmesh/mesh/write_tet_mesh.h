// Writing a TetMesh for finite-element and visualisation tools, each file written atomically
// (io::write_atomic: a temporary beside the target, renamed on success):
//   .vtu   VTK XML UnstructuredGrid, inline base64 binary (UInt64 headers), VTK_TETRA cells, cell data
//          `material` (Int32);
//   .msh   Gmsh 4.1 ASCII: one volume entity and one physical group "material_<m>" per material
//          (physical tag m; background 0 gets tag 65536), all nodes in the first entity's block;
//   .mesh  Medit (INRIA) ASCII, MeshVersionFormatted 2: tetrahedra references = materials;
//   .inp   Abaqus: *Node, and one *Element, type=C3D4, elset=MAT_<m> block per material.
// Indices are written 1-based where the format is 1-based. Tets keep hewmesh's positive orientation,
// which is what all four formats expect. Throws Error(Unsupported) for another extension, Error(Io) when
// the file cannot be written.
#pragma once
#include <hewmesh/tet_mesh.h>

#include <filesystem>
#include <string>

namespace hewmesh::mesh {

enum class TetMeshFormat { Vtu, Msh, Medit, Abaqus };

// From the file extension (.vtu, .msh, .mesh, .inp; case-insensitive).
TetMeshFormat tet_mesh_format(const std::filesystem::path& file);
const char* to_string(TetMeshFormat f) noexcept;

void write_tet_mesh(const TetMesh& mesh, const std::filesystem::path& file);
void write_tet_mesh(const TetMesh& mesh, const std::filesystem::path& file, TetMeshFormat format);

}  // namespace hewmesh::mesh
