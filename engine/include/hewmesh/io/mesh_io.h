// Mesh files: tetrahedral and hexahedral meshes written for finite-element and visualisation tools and
// read back, one format enum for both kinds of cell, the format chosen by the file extension.
//
// Writing (each file atomically: a temporary beside the target, renamed on success, atomic_write.h):
//   .vtu   VTK XML UnstructuredGrid, inline base64 binary (UInt64 headers), VTK_TETRA (10) or
//          VTK_HEXAHEDRON (12) cells, cell data `material` (Int32);
//   .msh   Gmsh 4.1 ASCII: one volume entity and one physical group "material_<m>" per material
//          (physical tag m; background 0 gets tag 65536), all nodes in the first entity's block;
//   .mesh  Medit (INRIA) ASCII, MeshVersionFormatted 2: Tetrahedra or Hexahedra, references = materials;
//   .inp   Abaqus: *Node, and one *Element, type=C3D4|C3D8, elset=MAT_<m> block per material.
// Cells keep hewmesh's vertex order and positive orientation (VTK's, which is also Gmsh's, Medit's and
// Abaqus'); indices are 1-based where the format counts from 1; coordinates in mm, shortest round-trip
// decimal in the text formats.
//
// In .msh and .inp every cell keeps its number as its element tag, so what these writers write reads back
// identically (vertices, cells in order, materials) in every format.
//
// Reading (every format is validated before use: counts against the data actually present, every index in
// range, one kind of cell, no repeated section or tag, numbers whole and finite; nothing is allocated from
// a count before the count is bounded by the bytes left in the file):
//   .vtu   VTK XML UnstructuredGrid, one Piece; DataArrays ascii, inline binary (base64) or appended (raw or
//          base64), uncompressed or vtkZLibDataCompressor, header_type UInt32 or UInt64, little-endian;
//          cells all VTK_TETRA or all VTK_HEXAHEDRON; materials from the cell array `material` (else
//          `medit:ref`, else `gmsh:physical` with 65536 meaning 0, else 0).
//   .msh   Gmsh 2.2 or 4.1, ASCII or binary; tetrahedra (type 4) or hexahedra (type 5), lower-dimensional
//          elements skipped; material = physical tag (65536 meaning 0), else 0; node and element tags any
//          unique positive integers, vertices and cells in tag order.
//   .mesh  Medit ASCII: Vertices, then Tetrahedra or Hexahedra with references = materials; a fixed list of
//          other sections skipped; each section once.
//   .inp   Abaqus: *NODE, *ELEMENT with TYPE=C3D4* or C3D8* (other solids refused, non-solid elements
//          skipped), materials from element sets MAT_<m> (an *ELEMENT's ELSET or *ELSET lists, GENERATE
//          too), else 0; vertices and cells in number order.
//
// Throws Error(Unsupported) for an unknown extension (naming the accepted ones) or an unsupported
// encoding, element type or version; Error(InvalidInput) "<file>: line N: ..." (or "byte N" in binary
// data) naming what was wrong and what was expected; Error(Io) when the file cannot be read or written.
#pragma once
#include <hewmesh/hex_mesh.h>
#include <hewmesh/tet_mesh.h>

#include <filesystem>

namespace hewmesh::io {

enum class MeshFormat { Vtu, Gmsh41, Medit, Abaqus };

// From the file extension (.vtu, .msh, .mesh, .inp; case-insensitive).
MeshFormat mesh_format(const std::filesystem::path& file);
const char* to_string(MeshFormat f) noexcept;

void write_tet_mesh(const TetMesh& mesh, const std::filesystem::path& file);
void write_tet_mesh(const TetMesh& mesh, const std::filesystem::path& file, MeshFormat format);
void write_hex_mesh(const HexMesh& mesh, const std::filesystem::path& file);
void write_hex_mesh(const HexMesh& mesh, const std::filesystem::path& file, MeshFormat format);

TetMesh read_tet_mesh(const std::filesystem::path& file);
HexMesh read_hex_mesh(const std::filesystem::path& file);

// Either kind, as the file has it (a file without cells reads as an empty tet mesh).
struct VolumeMeshFile {
  bool hexahedral = false;
  TetMesh tets;
  HexMesh hexes;
};
VolumeMeshFile read_volume_mesh(const std::filesystem::path& file);

}  // namespace hewmesh::io
