#include <hewmesh/error.h>
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/io/hex_mesh_io.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <ostream>
#include <vector>

namespace hewmesh::io {
namespace {

// Fixed-buffer number formatting (17 significant digits round-trip a double).
struct Line {
  char buf[512];
  int n = 0;
  Line& num(double x) {
    n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), n ? " %.17g" : "%.17g", x);
    return *this;
  }
  Line& num(int64_t x) {
    n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), n ? " %lld" : "%lld", static_cast<long long>(x));
    return *this;
  }
  Line& sep(const char* s) {
    n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), "%s", s);
    return *this;
  }
  void put(std::ostream& o) {
    buf[n++] = '\n';
    o.write(buf, n);
    n = 0;
  }
};

template <class T>
void put_block(std::ostream& o, const std::vector<T>& v) {
  const uint64_t bytes = v.size() * sizeof(T);
  o.write(reinterpret_cast<const char*>(&bytes), sizeof bytes);
  o.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(bytes));
}

void write_vtu(const HexMesh& m, std::ostream& o) {
  std::vector<double> points;
  points.reserve(3 * m.vertices.size());
  for (const auto& x : m.vertices) points.insert(points.end(), {x[0], x[1], x[2]});
  std::vector<int32_t> conn, offsets, material;
  std::vector<uint8_t> types(m.hexes.size(), 12);
  conn.reserve(8 * m.hexes.size());
  for (std::size_t h = 0; h < m.hexes.size(); ++h) {
    conn.insert(conn.end(), m.hexes[h].begin(), m.hexes[h].end());
    offsets.push_back(static_cast<int32_t>(8 * (h + 1)));
    material.push_back(m.materials[h]);
  }
  const uint64_t hdr = 8;
  const uint64_t o_pts = 0, o_conn = o_pts + hdr + points.size() * 8, o_off = o_conn + hdr + conn.size() * 4,
                 o_typ = o_off + hdr + offsets.size() * 4, o_mat = o_typ + hdr + types.size();
  const bool le = [] {
    const uint16_t one = 1;
    return *reinterpret_cast<const uint8_t*>(&one) == 1;
  }();
  HEWMESH_ASSERT(le, "the VTU writer assumes a little-endian host");
  o << "<?xml version=\"1.0\"?>\n"
    << "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
    << "  <UnstructuredGrid>\n"
    << "    <Piece NumberOfPoints=\"" << m.vertices.size() << "\" NumberOfCells=\"" << m.hexes.size() << "\">\n"
    << "      <Points>\n"
    << "        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"appended\" offset=\"" << o_pts << "\"/>\n"
    << "      </Points>\n"
    << "      <Cells>\n"
    << "        <DataArray type=\"Int32\" Name=\"connectivity\" format=\"appended\" offset=\"" << o_conn << "\"/>\n"
    << "        <DataArray type=\"Int32\" Name=\"offsets\" format=\"appended\" offset=\"" << o_off << "\"/>\n"
    << "        <DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"" << o_typ << "\"/>\n"
    << "      </Cells>\n"
    << "      <CellData Scalars=\"material\">\n"
    << "        <DataArray type=\"Int32\" Name=\"material\" format=\"appended\" offset=\"" << o_mat << "\"/>\n"
    << "      </CellData>\n"
    << "    </Piece>\n"
    << "  </UnstructuredGrid>\n"
    << "  <AppendedData encoding=\"raw\">\n_";
  put_block(o, points);
  put_block(o, conn);
  put_block(o, offsets);
  put_block(o, types);
  put_block(o, material);
  o << "\n  </AppendedData>\n</VTKFile>\n";
}

void write_msh(const HexMesh& m, std::ostream& o) {
  const auto mats = m.material_list();
  o << "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n";
  o << "$PhysicalNames\n" << mats.size() << "\n";
  for (uint16_t t : mats) o << "3 " << t << " \"material_" << t << "\"\n";
  o << "$EndPhysicalNames\n";
  // Volume entity k+1 carries material mats[k] as its physical tag (entity tags must be >= 1).
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  if (!m.vertices.empty()) lo = hi = m.vertices[0];
  for (const auto& x : m.vertices) lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
  o << "$Entities\n0 0 0 " << mats.size() << "\n";
  Line l;
  for (std::size_t k = 0; k < mats.size(); ++k) {
    l.num(static_cast<int64_t>(k + 1)).num(lo[0]).num(lo[1]).num(lo[2]).num(hi[0]).num(hi[1]).num(hi[2]);
    l.num(int64_t{1}).num(static_cast<int64_t>(mats[k])).num(int64_t{0}).put(o);
  }
  o << "$EndEntities\n";
  const auto nv = static_cast<int64_t>(m.vertices.size());
  o << "$Nodes\n1 " << nv << " 1 " << nv << "\n3 1 0 " << nv << "\n";
  for (int64_t v = 1; v <= nv; ++v) l.num(v).put(o);
  for (const auto& x : m.vertices) l.num(x[0]).num(x[1]).num(x[2]).put(o);
  o << "$EndNodes\n";
  std::vector<std::vector<std::size_t>> by(mats.size());
  for (std::size_t h = 0; h < m.hexes.size(); ++h)
    by[static_cast<std::size_t>(std::lower_bound(mats.begin(), mats.end(), m.materials[h]) - mats.begin())].push_back(h);
  o << "$Elements\n" << mats.size() << " " << m.hexes.size() << " 1 " << m.hexes.size() << "\n";
  int64_t tag = 1;
  for (std::size_t k = 0; k < mats.size(); ++k) {
    o << "3 " << (k + 1) << " 5 " << by[k].size() << "\n";
    for (std::size_t h : by[k]) {
      l.num(tag++);
      for (int32_t v : m.hexes[h]) l.num(static_cast<int64_t>(v) + 1);
      l.put(o);
    }
  }
  o << "$EndElements\n";
}

void write_medit(const HexMesh& m, std::ostream& o) {
  o << "MeshVersionFormatted 2\nDimension 3\nVertices\n" << m.vertices.size() << "\n";
  Line l;
  for (const auto& x : m.vertices) l.num(x[0]).num(x[1]).num(x[2]).num(int64_t{0}).put(o);
  o << "Hexahedra\n" << m.hexes.size() << "\n";
  for (std::size_t h = 0; h < m.hexes.size(); ++h) {
    for (int32_t v : m.hexes[h]) l.num(static_cast<int64_t>(v) + 1);
    l.num(static_cast<int64_t>(m.materials[h])).put(o);
  }
  o << "End\n";
}

void write_abaqus(const HexMesh& m, std::ostream& o) {
  o << "*HEADING\nhewmesh hexahedral mesh (mm)\n*NODE\n";
  Line l;
  for (std::size_t v = 0; v < m.vertices.size(); ++v) {
    const auto& x = m.vertices[v];
    l.num(static_cast<int64_t>(v + 1)).sep(",").num(x[0]).sep(",").num(x[1]).sep(",").num(x[2]).put(o);
  }
  int64_t tag = 1;
  for (uint16_t mat : m.material_list()) {
    o << "*ELEMENT, TYPE=C3D8, ELSET=MATERIAL_" << mat << "\n";
    for (std::size_t h = 0; h < m.hexes.size(); ++h) {
      if (m.materials[h] != mat) continue;
      l.num(tag++);
      for (int32_t v : m.hexes[h]) l.sep(",").num(static_cast<int64_t>(v) + 1);
      l.put(o);
    }
  }
}

}  // namespace

HexMeshFormat hex_mesh_format_of(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".vtu") return HexMeshFormat::Vtu;
  if (ext == ".msh") return HexMeshFormat::Gmsh41;
  if (ext == ".mesh") return HexMeshFormat::Medit;
  if (ext == ".inp") return HexMeshFormat::Abaqus;
  fail(ErrorKind::InvalidInput, file.string() + ": unknown mesh format '" + ext +
                                    "'; expected .vtu (VTK), .msh (Gmsh 4.1), .mesh (Medit) or .inp (Abaqus)");
}

void write_hex_mesh(const HexMesh& mesh, const std::filesystem::path& file) {
  write_hex_mesh(mesh, file, hex_mesh_format_of(file));
}

void write_hex_mesh(const HexMesh& mesh, const std::filesystem::path& file, HexMeshFormat format) {
  HEWMESH_ASSERT(mesh.materials.size() == mesh.hexes.size(), "hex mesh material array size");
  write_atomic(file, [&](std::ostream& o) {
    switch (format) {
      case HexMeshFormat::Vtu: write_vtu(mesh, o); break;
      case HexMeshFormat::Gmsh41: write_msh(mesh, o); break;
      case HexMeshFormat::Medit: write_medit(mesh, o); break;
      case HexMeshFormat::Abaqus: write_abaqus(mesh, o); break;
    }
  });
}

}  // namespace hewmesh::io
