// Writing hex meshes for FE solvers and viewers, format chosen by the file extension:
//   .vtu   VTK XML UnstructuredGrid, VTK_HEXAHEDRON (12) cells, raw appended little-endian binary
//          (UInt64 block headers), cell data `material` (Int32);
//   .msh   Gmsh 4.1 ASCII: one volume entity per material whose physical tag is the material; 8-node
//          hexahedra (type 5);
//   .mesh  Medit (MeshVersionFormatted 2): Vertices and Hexahedra, the material as the reference;
//   .inp   Abaqus: *NODE, then one *ELEMENT, TYPE=C3D8, ELSET=MATERIAL_<m> block per material.
// All four use the hex vertex order of hex_mesh.h (VTK's, which is also Gmsh's, Medit's and C3D8's)
// and 1-based node numbers where the format counts from 1. Coordinates in mm, 17 significant digits.
// Written to a temporary beside the target and renamed on success (atomic_write.h); throws
// Error(InvalidInput) for an unknown extension and Error(Io) when the file cannot be written.
#pragma once
#include <hewmesh/hex_mesh.h>

#include <filesystem>
#include <string>

namespace hewmesh::io {

enum class HexMeshFormat { Vtu, Gmsh41, Medit, Abaqus };

// From the extension (.vtu, .msh, .mesh, .inp; case-insensitive). Throws Error(InvalidInput) naming
// the file and the accepted extensions.
HexMeshFormat hex_mesh_format_of(const std::filesystem::path& file);

void write_hex_mesh(const HexMesh& mesh, const std::filesystem::path& file);
void write_hex_mesh(const HexMesh& mesh, const std::filesystem::path& file, HexMeshFormat format);

}  // namespace hewmesh::io
