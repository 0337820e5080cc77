// cell_mesh_writer: the four mesh file writers shared by write_tet_mesh (4-node tetrahedra) and
// write_hex_mesh (8-node hexahedra), so that both kinds of mesh are written the same way:
//   .vtu   VTK XML UnstructuredGrid, inline base64 binary (UInt64 headers), cell data `material` (Int32);
//   .msh   Gmsh 4.1 ASCII: one volume entity and one physical group "material_<m>" per material
//          (physical tag m; background 0 gets tag 65536), all nodes in the first entity's block; or
//          Gmsh 2.2 ASCII;
//   .mesh  Medit (INRIA) ASCII, MeshVersionFormatted 2: cell references = materials;
//   .inp   Abaqus: *Node, and one *Element, type=<C3D4|C3D8>, elset=MAT_<m> block per material.
// In .msh and .inp the cells are grouped by material but each keeps its number (element tag = cell index
// + 1), so readers that order cells by tag give back the cells in their original order. With names
// (mesh_names.h, MeshWriteOptions) each format also names the tissues and carries the interfaces
// (interface_faces), as mesh_io.h describes.
// Indices are 1-based where the format is 1-based; cells keep hewmesh's vertex order and positive
// orientation (VTK's, which is also Gmsh's, Medit's and Abaqus'). Internal to the engine.
#pragma once
#include <hewmesh/core/face_matching.h>
#include <hewmesh/io/mesh_io.h>

#include "mesh_names.h"

#include <Eigen/Core>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <map>
#include <ostream>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

namespace hewmesh::io::detail {

struct CellShape {
  uint8_t vtk_type;           // VTK_TETRA 10, VTK_HEXAHEDRON 12
  int gmsh_type;              // 4-node tetrahedron 4, 8-node hexahedron 5
  const char* medit_section;  // "Tetrahedra", "Hexahedra"
  const char* abaqus_type;    // "C3D4", "C3D8"
  const char* noun;           // "tetrahedral", "hexahedral"
  int gmsh_face_type;         // 3-node triangle 2, 4-node quadrangle 3
  const char* medit_faces;    // "Triangles", "Quadrilaterals"
};
inline constexpr CellShape kTetShape{10, 4, "Tetrahedra", "C3D4", "tetrahedral", 2, "Triangles"};
inline constexpr CellShape kHexShape{12, 5, "Hexahedra", "C3D8", "hexahedral", 3, "Quadrilaterals"};

// The local faces of a cell (outward, tet_mesh.h / hex_mesh.h) and Abaqus' number of each: C3D4 S1 is
// nodes 1-2-3, S2 1-4-2, S3 2-4-3, S4 3-4-1; C3D8 S1 1-2-3-4, S2 5-8-7-6, S3 1-5-6-2, S4 2-6-7-3,
// S5 3-7-8-4, S6 4-8-5-1.
template <std::size_t N>
struct CellFaces;
template <>
struct CellFaces<4> {
  static constexpr const auto& faces = kTetFaces;
  static constexpr std::array<int, 4> abaqus{3, 4, 2, 1};
};
template <>
struct CellFaces<8> {
  static constexpr const auto& faces = kHexFaces;
  static constexpr std::array<int, 6> abaqus{1, 2, 3, 4, 5, 6};
};

template <std::size_t N>
struct CellMeshView {
  const CellShape& shape;
  const std::vector<Eigen::Vector3d>& vertices;
  const std::vector<std::array<int32_t, N>>& cells;
  const std::vector<uint16_t>& materials;  // one per cell
};

// Buffered text output through fmt.
class TextOut {
 public:
  explicit TextOut(std::ostream& os) : os_(os) {}
  ~TextOut() { flush(); }
  template <class... A>
  void put(fmt::format_string<A...> f, A&&... a) {
    fmt::format_to(std::back_inserter(buf_), f, std::forward<A>(a)...);
    if (buf_.size() > (1 << 20)) flush();
  }
  void flush() {
    os_.write(buf_.data(), static_cast<std::streamsize>(buf_.size()));
    buf_.clear();
  }

 private:
  std::ostream& os_;
  fmt::memory_buffer buf_;
};

// Base64 (RFC 4648) of a byte stream, written as it comes.
class Base64Out {
 public:
  explicit Base64Out(std::ostream& os) : os_(os) {}
  void write(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
      pending_[npending_++] = p[i];
      if (npending_ == 3) emit(3);
    }
  }
  // Ends one base64 block (with '=' padding).
  void finish() {
    if (npending_ > 0) emit(npending_);
    os_.write(out_.data(), static_cast<std::streamsize>(out_.size()));
    out_.clear();
  }

 private:
  void emit(int n) {
    static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for (int i = n; i < 3; ++i) pending_[i] = 0;
    const unsigned v = (pending_[0] << 16) | (pending_[1] << 8) | pending_[2];
    out_.push_back(kAlphabet[(v >> 18) & 63]);
    out_.push_back(kAlphabet[(v >> 12) & 63]);
    out_.push_back(n > 1 ? kAlphabet[(v >> 6) & 63] : '=');
    out_.push_back(n > 2 ? kAlphabet[v & 63] : '=');
    npending_ = 0;
    if (out_.size() > (1 << 20)) {
      os_.write(out_.data(), static_cast<std::streamsize>(out_.size()));
      out_.clear();
    }
  }
  std::ostream& os_;
  unsigned char pending_[3]{};
  int npending_ = 0;
  std::string out_;
};

// One VTK inline binary array: a base64 UInt64 byte count, then the base64 data.
template <class Produce>
void vtu_array(std::ostream& os, const char* type, const char* name, int components, uint64_t bytes, Produce produce) {
  os << "        <DataArray type=\"" << type << "\"";
  if (name) os << " Name=\"" << name << "\"";
  if (components > 1) os << " NumberOfComponents=\"" << components << "\"";
  os << " format=\"binary\">\n          ";
  Base64Out b(os);
  b.write(&bytes, sizeof bytes);
  b.finish();
  produce(b);
  b.finish();
  os << "\n        </DataArray>\n";
}

// The faces of each interface (mesh_names.h's pairs): cell-face ids (cell·F + local face) of the lower
// material's cells, and of the cells on the mesh boundary, in match_faces' order.
template <std::size_t N>
std::map<std::pair<int, int>, std::vector<int64_t>> interface_faces(const CellMeshView<N>& m) {
  const auto& local = CellFaces<N>::faces;
  constexpr auto F = static_cast<int64_t>(std::tuple_size_v<std::remove_reference_t<decltype(local)>>);
  constexpr std::size_t K = std::tuple_size_v<std::remove_reference_t<decltype(local[0])>>;
  std::map<std::pair<int, int>, std::vector<int64_t>> out;
  core::match_faces<K>(m.vertices.size(), m.cells, local, [&](int64_t f, int64_t g) {
    const uint16_t a = m.materials[static_cast<std::size_t>(f / F)];
    if (g < 0) {
      out[{a, kOutside}].push_back(f);
      return;
    }
    const uint16_t b = m.materials[static_cast<std::size_t>(g / F)];
    if (a < b) out[{a, b}].push_back(f);
    else if (b < a) out[{b, a}].push_back(g);
  });
  return out;
}

using InterfaceFaces = std::map<std::pair<int, int>, std::vector<int64_t>>;

// The face's vertices, 1-based, in the cell's outward order.
template <std::size_t N>
void put_face(TextOut& out, const CellMeshView<N>& m, int64_t id, const char* sep) {
  const auto& local = CellFaces<N>::faces;
  constexpr auto F = static_cast<int64_t>(std::tuple_size_v<std::remove_reference_t<decltype(local)>>);
  const auto& cell = m.cells[static_cast<std::size_t>(id / F)];
  const auto& face = local[static_cast<std::size_t>(id % F)];
  for (std::size_t k = 0; k < face.size(); ++k) out.put("{}{}", k ? sep : "", cell[static_cast<std::size_t>(face[k])] + 1);
}

inline std::string xml_escaped(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '&') o += "&amp;";
    else if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

template <std::size_t N>
void write_vtu(const CellMeshView<N>& m, const MeshNames& names, std::ostream& os) {
  const uint64_t nv = m.vertices.size(), nt = m.cells.size();
  os << "<?xml version=\"1.0\"?>\n"
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
        "  <UnstructuredGrid>\n";
  if (names.named) {
    os << "    <FieldData>\n";
    for (const auto& [mat, name] : names.name)
      os << "      <DataArray type=\"Int32\" Name=\"" << xml_escaped(name) << "\" NumberOfTuples=\"2\" format=\"ascii\">"
         << names.material_number(mat) << " 3</DataArray>\n";
    os << "    </FieldData>\n";
  }
  os << "    <Piece NumberOfPoints=\"" << nv << "\" NumberOfCells=\"" << nt << "\">\n"
     << "      <Points>\n";
  vtu_array(os, "Float64", nullptr, 3, nv * 24, [&](Base64Out& b) {
    for (const auto& v : m.vertices) b.write(v.data(), 24);
  });
  os << "      </Points>\n      <Cells>\n";
  vtu_array(os, "Int32", "connectivity", 1, nt * 4 * N, [&](Base64Out& b) {
    for (const auto& t : m.cells) b.write(t.data(), 4 * N);
  });
  vtu_array(os, "Int64", "offsets", 1, nt * 8, [&](Base64Out& b) {
    for (uint64_t i = 1; i <= nt; ++i) {
      const int64_t o = static_cast<int64_t>(N * i);
      b.write(&o, 8);
    }
  });
  vtu_array(os, "UInt8", "types", 1, nt, [&](Base64Out& b) {
    for (uint64_t i = 0; i < nt; ++i) b.write(&m.shape.vtk_type, 1);
  });
  os << "      </Cells>\n      <CellData Scalars=\"material\">\n";
  vtu_array(os, "Int32", "material", 1, nt * 4, [&](Base64Out& b) {
    for (uint16_t mat : m.materials) {
      const int32_t v = names.material_number(mat);
      b.write(&v, 4);
    }
  });
  os << "      </CellData>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
}

// Cell indices grouped by material, materials ascending.
template <std::size_t N>
std::map<uint16_t, std::vector<std::size_t>> by_material(const CellMeshView<N>& m) {
  std::map<uint16_t, std::vector<std::size_t>> g;
  for (std::size_t t = 0; t < m.cells.size(); ++t) g[m.materials[t]].push_back(t);
  return g;
}

// A volume's physical tag: its number, background 0 as 65536 (Gmsh reserves 0).
inline int physical_tag(int number) { return number == 0 ? 65536 : number; }

// The cell's vertices, 1-based, separated by `sep`.
template <std::size_t N>
void put_cell(TextOut& out, const std::array<int32_t, N>& q, const char* sep) {
  for (std::size_t k = 0; k < N; ++k) out.put("{}{}", k ? sep : "", q[k] + 1);
}

// $PhysicalNames: each volume, then each distinct surface group.
inline void put_physical_names(TextOut& out, const MeshNames& n) {
  std::map<int, const std::string*> groups;
  for (const auto& f : n.interfaces) groups.emplace(f.number, &f.group);
  out.put("$PhysicalNames\n{}\n", n.name.size() + groups.size());
  for (const auto& [mat, name] : n.name)
    out.put("3 {} \"{}\"\n", physical_tag(n.material_number(mat)), n.named ? name : fmt::format("material_{}", mat));
  for (const auto& [number, group] : groups) out.put("2 {} \"{}\"\n", number, *group);
  out.put("$EndPhysicalNames\n");
}

template <std::size_t N>
void write_msh41(const CellMeshView<N>& m, const MeshNames& names, const InterfaceFaces& faces, std::ostream& os) {
  const auto groups = by_material(m);
  TextOut out(os);
  out.put("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n");
  put_physical_names(out, names);
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  if (!m.vertices.empty()) lo = hi = m.vertices[0];
  for (const auto& v : m.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  out.put("$Entities\n0 0 {} {}\n", names.interfaces.size(), groups.size());
  for (const auto& f : names.interfaces)
    out.put("{} {} {} {} {} {} {} 1 {} 0\n", f.entity, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], f.number);
  // Volume entities: 1, 2, ... by material, or each SimNIBS tag itself (as SimNIBS numbers its volumes).
  std::map<uint16_t, int> entity;
  for (const auto& [mat, cells] : groups) entity[mat] = names.simnibs ? names.material_number(mat) : static_cast<int>(entity.size()) + 1;
  for (const auto& [mat, cells] : groups)
    out.put("{} {} {} {} {} {} {} 1 {} 0\n", entity[mat], lo[0], lo[1], lo[2], hi[0], hi[1], hi[2],
            physical_tag(names.material_number(mat)));
  const std::size_t nv = m.vertices.size();
  out.put("$EndEntities\n$Nodes\n1 {} 1 {}\n3 1 0 {}\n", nv, nv, nv);
  for (std::size_t i = 1; i <= nv; ++i) out.put("{}\n", i);
  for (const auto& v : m.vertices) out.put("{} {} {}\n", v[0], v[1], v[2]);
  std::size_t nfaces = 0;
  for (const auto& f : names.interfaces) nfaces += faces.at({f.a, f.b}).size();
  const std::size_t total = m.cells.size() + nfaces;
  out.put("$EndNodes\n$Elements\n{} {} 1 {}\n", groups.size() + names.interfaces.size(), total, total);
  for (const auto& [mat, cells] : groups) {
    out.put("3 {} {} {}\n", entity[mat], m.shape.gmsh_type, cells.size());
    for (std::size_t t : cells) {
      out.put("{} ", t + 1);  // element tag = cell number
      put_cell(out, m.cells[t], " ");
      out.put("\n");
    }
  }
  std::size_t tag = m.cells.size();
  for (const auto& f : names.interfaces) {
    const auto& ids = faces.at({f.a, f.b});
    out.put("2 {} {} {}\n", f.entity, m.shape.gmsh_face_type, ids.size());
    for (int64_t id : ids) {
      out.put("{} ", ++tag);
      put_face(out, m, id, " ");
      out.put("\n");
    }
  }
  out.put("$EndElements\n");
}

// Gmsh 2.2 as SimNIBS writes it: no $PhysicalNames, cells in number order, physical = elementary tag.
template <std::size_t N>
void write_msh22(const CellMeshView<N>& m, const MeshNames& names, const InterfaceFaces& faces, std::ostream& os) {
  TextOut out(os);
  const std::size_t nv = m.vertices.size();
  out.put("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n{}\n", nv);
  for (std::size_t i = 0; i < nv; ++i) out.put("{} {} {} {}\n", i + 1, m.vertices[i][0], m.vertices[i][1], m.vertices[i][2]);
  std::size_t nfaces = 0;
  for (const auto& f : names.interfaces) nfaces += faces.at({f.a, f.b}).size();
  out.put("$EndNodes\n$Elements\n{}\n", m.cells.size() + nfaces);
  for (std::size_t t = 0; t < m.cells.size(); ++t) {
    const int tag = physical_tag(names.material_number(m.materials[t]));
    out.put("{} {} 2 {} {} ", t + 1, m.shape.gmsh_type, tag, tag);
    put_cell(out, m.cells[t], " ");
    out.put("\n");
  }
  std::size_t id = m.cells.size();
  for (const auto& f : names.interfaces)
    for (int64_t face : faces.at({f.a, f.b})) {
      out.put("{} {} 2 {} {} ", ++id, m.shape.gmsh_face_type, f.number, f.number);
      put_face(out, m, face, " ");
      out.put("\n");
    }
  out.put("$EndElements\n");
}

template <std::size_t N>
void write_medit(const CellMeshView<N>& m, const MeshNames& names, const InterfaceFaces& faces, std::ostream& os) {
  TextOut out(os);
  out.put("MeshVersionFormatted 2\n");
  if (names.named) {
    out.put("# hewmesh tissues ({} reference: name)\n", m.shape.medit_section);
    for (const auto& [mat, name] : names.name) out.put("#   {} {}\n", names.material_number(mat), name);
    out.put("# hewmesh interfaces ({} reference: tissue|tissue)\n", m.shape.medit_faces);
    for (const auto& f : names.interfaces) out.put("#   {} {}\n", f.number, f.name);
  }
  out.put("Dimension 3\nVertices\n{}\n", m.vertices.size());
  for (const auto& v : m.vertices) out.put("{} {} {} 0\n", v[0], v[1], v[2]);
  out.put("{}\n{}\n", m.shape.medit_section, m.cells.size());
  for (std::size_t t = 0; t < m.cells.size(); ++t) {
    put_cell(out, m.cells[t], " ");
    out.put(" {}\n", names.material_number(m.materials[t]));
  }
  if (names.named) {
    std::size_t nfaces = 0;
    for (const auto& f : names.interfaces) nfaces += faces.at({f.a, f.b}).size();
    out.put("{}\n{}\n", m.shape.medit_faces, nfaces);
    for (const auto& f : names.interfaces)
      for (int64_t id : faces.at({f.a, f.b})) {
        put_face(out, m, id, " ");
        out.put(" {}\n", f.number);
      }
  }
  out.put("End\n");
}

// One Abaqus set: its numbers, 16 a line.
inline void put_set(TextOut& out, const std::string& keyword, const std::vector<std::size_t>& ids) {
  out.put("{}\n", keyword);
  for (std::size_t i = 0; i < ids.size(); ++i) out.put("{}{}", ids[i], (i % 16 == 15 || i + 1 == ids.size()) ? "\n" : ", ");
}

// *Elset per tissue; per interface the element-face sets of the lower tissue's elements and the *Surface.
template <std::size_t N>
void put_abaqus_names(TextOut& out, const CellMeshView<N>& m, const MeshNames& names, const InterfaceFaces& faces) {
  const auto& local = CellFaces<N>::faces;
  constexpr std::size_t F = std::tuple_size_v<std::remove_reference_t<decltype(local)>>;
  out.put("** Tissues: one element set each\n");
  for (const auto& [mat, cells] : by_material(m)) {
    std::vector<std::size_t> ids;
    for (std::size_t t : cells) ids.push_back(t + 1);
    put_set(out, "*Elset, elset=" + names.abaqus.at(mat), ids);
  }
  out.put("** Interfaces: element-based surfaces on the first tissue's elements, outward from it\n");
  for (const auto& f : names.interfaces) {
    std::array<std::vector<std::size_t>, F> by_face;
    for (int64_t id : faces.at({f.a, f.b}))
      by_face[static_cast<std::size_t>(id) % F].push_back(static_cast<std::size_t>(id) / F + 1);
    std::string lines;
    for (std::size_t k = 0; k < F; ++k) {
      if (by_face[k].empty()) continue;
      const std::string set = fmt::format("{}_S{}", f.abaqus, CellFaces<N>::abaqus[k]);
      std::sort(by_face[k].begin(), by_face[k].end());
      put_set(out, "*Elset, elset=" + set, by_face[k]);
      lines += fmt::format("{}, S{}\n", set, CellFaces<N>::abaqus[k]);
    }
    out.put("** {}\n*Surface, type=ELEMENT, name={}\n{}", f.name, f.abaqus, lines);
  }
}

template <std::size_t N>
void write_abaqus(const CellMeshView<N>& m, const MeshNames& names, const InterfaceFaces& faces, std::ostream& os) {
  TextOut out(os);
  out.put("*Heading\n hewmesh " HEWMESH_VERSION " {} mesh ({} nodes, {} {} elements)\n*Node\n", m.shape.noun,
          m.vertices.size(), m.cells.size(), m.shape.abaqus_type);
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const auto& v = m.vertices[i];
    out.put("{}, {}, {}, {}\n", i + 1, v[0], v[1], v[2]);
  }
  for (const auto& [mat, cells] : by_material(m)) {
    out.put("*Element, type={}, elset=MAT_{}\n", m.shape.abaqus_type, names.material_number(mat));
    for (std::size_t t : cells) {
      out.put("{}, ", t + 1);  // element number = cell number (see write_msh41)
      put_cell(out, m.cells[t], ", ");
      out.put("\n");
    }
  }
  if (names.named) put_abaqus_names(out, m, names, faces);
}

template <std::size_t N>
void write_cells(const CellMeshView<N>& m, MeshFormat format, const MeshWriteOptions& options, const std::string& file,
                 std::ostream& os) {
  std::vector<uint16_t> materials;
  for (const auto& [mat, cells] : by_material(m)) materials.push_back(mat);
  InterfaceFaces faces;
  if (options.named() && format != MeshFormat::Vtu) faces = interface_faces(m);
  std::vector<std::pair<int, int>> pairs;
  for (const auto& [p, ids] : faces) pairs.push_back(p);
  const MeshNames names = mesh_names(materials, pairs, options, file);
  switch (format) {
    case MeshFormat::Vtu: write_vtu(m, names, os); break;
    case MeshFormat::Gmsh41:
      if (options.msh == GmshVersion::V22) write_msh22(m, names, faces, os);
      else write_msh41(m, names, faces, os);
      break;
    case MeshFormat::Medit: write_medit(m, names, faces, os); break;
    case MeshFormat::Abaqus: write_abaqus(m, names, faces, os); break;
  }
}

}  // namespace hewmesh::io::detail
