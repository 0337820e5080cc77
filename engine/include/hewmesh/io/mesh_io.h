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
// In .msh and .inp every cell keeps its number (element tag = cell index + 1) though cells are grouped by
// material.
//
// Names (MeshWriteOptions): with a tissue table (core/tissue_table.h) each file also names its tissues
// and carries the interfaces between them, the surface of tissue pair (a, b), a < b, made of the faces of
// a's cells that touch b's (oriented out of a), and the boundary "a|outside", made of a's faces on the mesh
// boundary:
//   .vtu   FieldData: one Int32 array per tissue named after it, holding (number, 3) (meshio's field_data
//          convention, so meshio's Gmsh writer turns it into physical names);
//   .msh   $PhysicalNames: "<tissue>" (dim 3) per tissue, "<a>|<b>" (dim 2) per interface, numbered
//          1, 2, ... in (a, b) order, each interface its own surface entity with its triangles (tets) or
//          quadrangles (hexes) as 2D elements after the cells;
//   .mesh  a comment table (reference -> name) and Triangles / Quadrilaterals with the interface numbers;
//   .inp   *Elset per tissue (its name, letters, digits and '_') and per interface a *Surface, type=ELEMENT
//          named "<A>_TO_<B>" built from element-face sets <name>_S1.. (Abaqus' face numbers).
// MeshTags::SimNIBS numbers as SimNIBS does (core/tissue_table.h): each material its SimNIBS tag (in
// `material`, physical tags, references and MAT_ sets), each interface 1000 + the tag first in SimNIBS's
// hierarchy (several pairs then share one physical surface, named "<tissue>_surface"); a table is then
// optional: without one the materials are taken as SimNIBS tags (charm's labels). GmshVersion::V22
// writes Gmsh 2.2 ASCII instead, the layout SimNIBS's own reader (simnibs mesh_io.read_msh) reads:
// MeshFormat, Nodes, Elements (physical = elementary tag, cells in number order, then the faces) and no
// $PhysicalNames, which that reader does not skip.
//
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
#include <hewmesh/core/tissue_table.h>
#include <hewmesh/hex_mesh.h>
#include <hewmesh/tet_mesh.h>

#include <filesystem>
#include <string_view>

namespace hewmesh::io {

enum class MeshFormat { Vtu, Gmsh41, Medit, Abaqus };

// From the file extension (.vtu, .msh, .mesh, .inp; case-insensitive).
MeshFormat mesh_format(const std::filesystem::path& file);
const char* to_string(MeshFormat f) noexcept;

enum class MeshTags { Labels, SimNIBS };
MeshTags parse_mesh_tags(std::string_view s);  // "labels" | "simnibs"; throws Error(InvalidInput)
enum class GmshVersion { V41, V22 };
GmshVersion parse_gmsh_version(std::string_view s);  // "4.1" | "2.2"; throws Error(InvalidInput)

struct MeshWriteOptions {
  core::TissueTable tissues;         // empty: materials by number ("material_<m>"), no interfaces
  MeshTags tags = MeshTags::Labels;  // SimNIBS: SimNIBS's numbers; throws Error(InvalidInput) for a
                                     // material whose tissue has no SimNIBS tag
  GmshVersion msh = GmshVersion::V41;
  bool named() const { return !tissues.empty() || tags == MeshTags::SimNIBS; }
};

void write_tet_mesh(const TetMesh& mesh, const std::filesystem::path& file);
void write_tet_mesh(const TetMesh& mesh, const std::filesystem::path& file, MeshFormat format);
void write_hex_mesh(const HexMesh& mesh, const std::filesystem::path& file);
void write_hex_mesh(const HexMesh& mesh, const std::filesystem::path& file, MeshFormat format);
void write_tet_mesh(const TetMesh& mesh, const std::filesystem::path& file, const MeshWriteOptions& options);
void write_tet_mesh(const TetMesh& mesh, const std::filesystem::path& file, MeshFormat format,
                    const MeshWriteOptions& options);
void write_hex_mesh(const HexMesh& mesh, const std::filesystem::path& file, const MeshWriteOptions& options);
void write_hex_mesh(const HexMesh& mesh, const std::filesystem::path& file, MeshFormat format,
                    const MeshWriteOptions& options);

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
