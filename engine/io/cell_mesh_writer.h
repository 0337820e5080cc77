// cell_mesh_writer: the four mesh file writers shared by write_tet_mesh (4-node tetrahedra) and
// write_hex_mesh (8-node hexahedra), so that both kinds of mesh are written the same way:
//   .vtu   VTK XML UnstructuredGrid, inline base64 binary (UInt64 headers), cell data `material` (Int32);
//   .msh   Gmsh 4.1 ASCII: one volume entity and one physical group "material_<m>" per material
//          (physical tag m; background 0 gets tag 65536), all nodes in the first entity's block;
//   .mesh  Medit (INRIA) ASCII, MeshVersionFormatted 2: cell references = materials;
//   .inp   Abaqus: *Node, and one *Element, type=<C3D4|C3D8>, elset=MAT_<m> block per material.
// In .msh and .inp the cells are grouped by material but each keeps its number (element tag = cell index
// + 1), so the readers, which order cells by tag, give back the cells in their original order.
// Indices are 1-based where the format is 1-based; cells keep hewmesh's vertex order and positive
// orientation (VTK's, which is also Gmsh's, Medit's and Abaqus'). Internal to the engine.
#pragma once
#include <hewmesh/io/mesh_io.h>

#include <Eigen/Core>
#include <fmt/format.h>

#include <array>
#include <cstdint>
#include <map>
#include <ostream>
#include <string>
#include <vector>

namespace hewmesh::io::detail {

struct CellShape {
  uint8_t vtk_type;           // VTK_TETRA 10, VTK_HEXAHEDRON 12
  int gmsh_type;              // 4-node tetrahedron 4, 8-node hexahedron 5
  const char* medit_section;  // "Tetrahedra", "Hexahedra"
  const char* abaqus_type;    // "C3D4", "C3D8"
  const char* noun;           // "tetrahedral", "hexahedral"
};
inline constexpr CellShape kTetShape{10, 4, "Tetrahedra", "C3D4", "tetrahedral"};
inline constexpr CellShape kHexShape{12, 5, "Hexahedra", "C3D8", "hexahedral"};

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

template <std::size_t N>
void write_vtu(const CellMeshView<N>& m, std::ostream& os) {
  const uint64_t nv = m.vertices.size(), nt = m.cells.size();
  os << "<?xml version=\"1.0\"?>\n"
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
        "  <UnstructuredGrid>\n"
     << "    <Piece NumberOfPoints=\"" << nv << "\" NumberOfCells=\"" << nt << "\">\n"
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
      const int32_t v = mat;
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

inline int physical_tag(uint16_t material) { return material == 0 ? 65536 : material; }

// The cell's vertices, 1-based, separated by `sep`.
template <std::size_t N>
void put_cell(TextOut& out, const std::array<int32_t, N>& q, const char* sep) {
  for (std::size_t k = 0; k < N; ++k) out.put("{}{}", k ? sep : "", q[k] + 1);
}

template <std::size_t N>
void write_msh(const CellMeshView<N>& m, std::ostream& os) {
  const auto groups = by_material(m);
  TextOut out(os);
  out.put("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n{}\n", groups.size());
  for (const auto& [mat, tets] : groups) out.put("3 {} \"material_{}\"\n", physical_tag(mat), mat);
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  if (!m.vertices.empty()) lo = hi = m.vertices[0];
  for (const auto& v : m.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  out.put("$EndPhysicalNames\n$Entities\n0 0 0 {}\n", groups.size());
  int entity = 0;
  for (const auto& [mat, tets] : groups)
    out.put("{} {} {} {} {} {} {} 1 {} 0\n", ++entity, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], physical_tag(mat));
  const std::size_t nv = m.vertices.size();
  out.put("$EndEntities\n$Nodes\n1 {} 1 {}\n3 1 0 {}\n", nv, nv, nv);
  for (std::size_t i = 1; i <= nv; ++i) out.put("{}\n", i);
  for (const auto& v : m.vertices) out.put("{} {} {}\n", v[0], v[1], v[2]);
  out.put("$EndNodes\n$Elements\n{} {} 1 {}\n", groups.size(), m.cells.size(), m.cells.size());
  entity = 0;
  for (const auto& [mat, tets] : groups) {
    out.put("3 {} {} {}\n", ++entity, m.shape.gmsh_type, tets.size());
    for (std::size_t t : tets) {
      out.put("{} ", t + 1);  // element tag = cell number, so that a reader ordering by tag gets the cells back in order
      put_cell(out, m.cells[t], " ");
      out.put("\n");
    }
  }
  out.put("$EndElements\n");
}

template <std::size_t N>
void write_medit(const CellMeshView<N>& m, std::ostream& os) {
  TextOut out(os);
  out.put("MeshVersionFormatted 2\nDimension 3\nVertices\n{}\n", m.vertices.size());
  for (const auto& v : m.vertices) out.put("{} {} {} 0\n", v[0], v[1], v[2]);
  out.put("{}\n{}\n", m.shape.medit_section, m.cells.size());
  for (std::size_t t = 0; t < m.cells.size(); ++t) {
    put_cell(out, m.cells[t], " ");
    out.put(" {}\n", m.materials[t]);
  }
  out.put("End\n");
}

template <std::size_t N>
void write_abaqus(const CellMeshView<N>& m, std::ostream& os) {
  TextOut out(os);
  out.put("*Heading\n hewmesh " HEWMESH_VERSION " {} mesh ({} nodes, {} {} elements)\n*Node\n", m.shape.noun,
          m.vertices.size(), m.cells.size(), m.shape.abaqus_type);
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const auto& v = m.vertices[i];
    out.put("{}, {}, {}, {}\n", i + 1, v[0], v[1], v[2]);
  }
  for (const auto& [mat, tets] : by_material(m)) {
    out.put("*Element, type={}, elset=MAT_{}\n", m.shape.abaqus_type, mat);
    for (std::size_t t : tets) {
      out.put("{}, ", t + 1);  // element number = cell number (see write_msh)
      put_cell(out, m.cells[t], ", ");
      out.put("\n");
    }
  }
}

template <std::size_t N>
void write_cells(const CellMeshView<N>& m, MeshFormat format, std::ostream& os) {
  switch (format) {
    case MeshFormat::Vtu: write_vtu(m, os); break;
    case MeshFormat::Gmsh41: write_msh(m, os); break;
    case MeshFormat::Medit: write_medit(m, os); break;
    case MeshFormat::Abaqus: write_abaqus(m, os); break;
  }
}

}  // namespace hewmesh::io::detail
