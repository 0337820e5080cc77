// Writing hex meshes for FE solvers and viewers, format chosen by the file extension, with the same
// writers as tet meshes (engine/mesh/cell_mesh_writer.h, see write_tet_mesh.h):
//   .vtu   VTK XML UnstructuredGrid, VTK_HEXAHEDRON (12) cells, inline base64 binary (UInt64 headers),
//          cell data `material` (Int32);
//   .msh   Gmsh 4.1 ASCII: one volume entity and physical group "material_<m>" per material (physical
//          tag m, 65536 for background 0); 8-node hexahedra (type 5);
//   .mesh  Medit (MeshVersionFormatted 2): Vertices and Hexahedra, the material as the reference;
//   .inp   Abaqus: *Node, then one *Element, type=C3D8, elset=MAT_<m> block per material.
// All four use the hex vertex order of hex_mesh.h (VTK's, which is also Gmsh's, Medit's and C3D8's)
// and 1-based node numbers where the format counts from 1. Coordinates in mm, shortest round-trip
// decimal. Written to a temporary beside the target and renamed on success (atomic_write.h); throws
// Error(InvalidInput) for an unknown extension and Error(Io) when the file cannot be written.
// mesh::read_hex_mesh (read_tet_mesh.h) reads .vtu and .mesh back.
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
