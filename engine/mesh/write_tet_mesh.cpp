#include <hewmesh/error.h>
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/mesh/write_tet_mesh.h>

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <map>
#include <ostream>
#include <vector>

namespace hewmesh::mesh {
namespace {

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

void write_vtu(const TetMesh& m, std::ostream& os) {
  const uint64_t nv = m.vertices.size(), nt = m.tets.size();
  os << "<?xml version=\"1.0\"?>\n"
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
        "  <UnstructuredGrid>\n"
     << "    <Piece NumberOfPoints=\"" << nv << "\" NumberOfCells=\"" << nt << "\">\n"
     << "      <Points>\n";
  vtu_array(os, "Float64", nullptr, 3, nv * 24, [&](Base64Out& b) {
    for (const auto& v : m.vertices) b.write(v.data(), 24);
  });
  os << "      </Points>\n      <Cells>\n";
  vtu_array(os, "Int32", "connectivity", 1, nt * 16, [&](Base64Out& b) {
    for (const auto& t : m.tets) b.write(t.data(), 16);
  });
  vtu_array(os, "Int64", "offsets", 1, nt * 8, [&](Base64Out& b) {
    for (uint64_t i = 1; i <= nt; ++i) {
      const int64_t o = static_cast<int64_t>(4 * i);
      b.write(&o, 8);
    }
  });
  vtu_array(os, "UInt8", "types", 1, nt, [&](Base64Out& b) {
    const uint8_t tetra = 10;  // VTK_TETRA
    for (uint64_t i = 0; i < nt; ++i) b.write(&tetra, 1);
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

// Tet indices grouped by material, materials ascending.
std::map<uint16_t, std::vector<std::size_t>> by_material(const TetMesh& m) {
  std::map<uint16_t, std::vector<std::size_t>> g;
  for (std::size_t t = 0; t < m.tets.size(); ++t) g[m.materials[t]].push_back(t);
  return g;
}

int physical_tag(uint16_t material) { return material == 0 ? 65536 : material; }

void write_msh(const TetMesh& m, std::ostream& os) {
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
  out.put("$EndNodes\n$Elements\n{} {} 1 {}\n", groups.size(), m.tets.size(), m.tets.size());
  std::size_t tag = 0;
  entity = 0;
  for (const auto& [mat, tets] : groups) {
    out.put("3 {} 4 {}\n", ++entity, tets.size());
    for (std::size_t t : tets) {
      const auto& q = m.tets[t];
      out.put("{} {} {} {} {}\n", ++tag, q[0] + 1, q[1] + 1, q[2] + 1, q[3] + 1);
    }
  }
  out.put("$EndElements\n");
}

void write_medit(const TetMesh& m, std::ostream& os) {
  TextOut out(os);
  out.put("MeshVersionFormatted 2\nDimension 3\nVertices\n{}\n", m.vertices.size());
  for (const auto& v : m.vertices) out.put("{} {} {} 0\n", v[0], v[1], v[2]);
  out.put("Tetrahedra\n{}\n", m.tets.size());
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    const auto& q = m.tets[t];
    out.put("{} {} {} {} {}\n", q[0] + 1, q[1] + 1, q[2] + 1, q[3] + 1, m.materials[t]);
  }
  out.put("End\n");
}

void write_abaqus(const TetMesh& m, std::ostream& os) {
  TextOut out(os);
  out.put("*Heading\n hewmesh " HEWMESH_VERSION " tetrahedral mesh ({} nodes, {} C3D4 elements)\n*Node\n",
          m.vertices.size(), m.tets.size());
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const auto& v = m.vertices[i];
    out.put("{}, {}, {}, {}\n", i + 1, v[0], v[1], v[2]);
  }
  std::size_t id = 0;
  for (const auto& [mat, tets] : by_material(m)) {
    out.put("*Element, type=C3D4, elset=MAT_{}\n", mat);
    for (std::size_t t : tets) {
      const auto& q = m.tets[t];
      out.put("{}, {}, {}, {}, {}\n", ++id, q[0] + 1, q[1] + 1, q[2] + 1, q[3] + 1);
    }
  }
}

}  // namespace

TetMeshFormat tet_mesh_format(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".vtu") return TetMeshFormat::Vtu;
  if (ext == ".msh") return TetMeshFormat::Msh;
  if (ext == ".mesh") return TetMeshFormat::Medit;
  if (ext == ".inp") return TetMeshFormat::Abaqus;
  fail(ErrorKind::Unsupported, file.string() + ": unknown mesh extension '" + ext +
                                   "'; expected .vtu, .msh (Gmsh 4.1), .mesh (Medit) or .inp (Abaqus)");
}

const char* to_string(TetMeshFormat f) noexcept {
  switch (f) {
    case TetMeshFormat::Vtu: return "vtu";
    case TetMeshFormat::Msh: return "msh";
    case TetMeshFormat::Medit: return "medit";
    case TetMeshFormat::Abaqus: return "abaqus";
  }
  return "?";
}

void write_tet_mesh(const TetMesh& mesh, const std::filesystem::path& file) {
  write_tet_mesh(mesh, file, tet_mesh_format(file));
}

void write_tet_mesh(const TetMesh& mesh, const std::filesystem::path& file, TetMeshFormat format) {
  if (mesh.materials.size() != mesh.tets.size())
    fail(ErrorKind::InvalidInput, file.string() + ": tet mesh has " + std::to_string(mesh.tets.size()) +
                                      " tets but " + std::to_string(mesh.materials.size()) + " materials");
  io::write_atomic(file, [&](std::ostream& os) {
    switch (format) {
      case TetMeshFormat::Vtu: write_vtu(mesh, os); break;
      case TetMeshFormat::Msh: write_msh(mesh, os); break;
      case TetMeshFormat::Medit: write_medit(mesh, os); break;
      case TetMeshFormat::Abaqus: write_abaqus(mesh, os); break;
    }
  });
}

}  // namespace hewmesh::mesh
