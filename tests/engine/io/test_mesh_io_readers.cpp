// The mesh readers: what our writers write reads back identically in every format (tets and hexes, cells
// in order, materials 0 and 65535 included); files from other writers (meshio's VTU ascii/binary/zlib,
// Gmsh 2.2 and 4.1 ASCII and binary, Medit, Abaqus, and hand-made appended raw/base64 VTU) read to the
// same mesh (and Gmsh's own 4.1 and 2.2 files, converted by gmsh, where it is installed); tags in any order and *ELSET GENERATE are understood.
#include <hewmesh/error.h>
#include <hewmesh/io/mesh_io.h>
#include <hewmesh/mesh/dual_contour_hex.h>
#include <hewmesh/mesh/dual_contour_tet.h>

#include <catch2/catch.hpp>
#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "test_support.h"

using namespace hewmesh;
namespace fs = std::filesystem;

namespace {

// Cells that need not form a valid mesh: the readers check indices, not geometry. Awkward coordinates
// (thirds, tiny and huge magnitudes) test that every format keeps doubles exactly.
template <std::size_t N>
void fill(std::vector<Eigen::Vector3d>& v, std::vector<std::array<int32_t, N>>& cells, std::vector<uint16_t>& mats) {
  for (int i = 0; i < 20; ++i) v.emplace_back(i / 3.0, -2.5e-7 * i, 1e200 * (i % 3) + 0.1);
  const uint16_t m[] = {3, 0, 65535, 3, 1, 0, 7};
  for (int c = 0; c < 14; ++c) {
    std::array<int32_t, N> q;
    for (std::size_t k = 0; k < N; ++k) q[k] = static_cast<int32_t>((c * 7 + k * 3) % 20);
    cells.push_back(q);
    mats.push_back(m[c % 7]);
  }
}

std::string python() {
  const char* p = std::getenv("HEWMESH_PYTHON");
  return p && *p ? p : "/usr/bin/python3";
}

// (material, cell) pairs sorted: the mesh up to the order of its cells.
template <std::size_t N>
std::vector<std::pair<uint16_t, std::array<int32_t, N>>> cell_set(const std::vector<std::array<int32_t, N>>& c,
                                                                  const std::vector<uint16_t>& m) {
  std::vector<std::pair<uint16_t, std::array<int32_t, N>>> s;
  for (std::size_t i = 0; i < c.size(); ++i) s.push_back({m[i], c[i]});
  std::sort(s.begin(), s.end());
  return s;
}

double max_distance(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, (a[i] - b[i]).norm());
  return d;
}

// Cells renumbered onto the vertices of `to` by position (rounded to 1e-9 mm): Gmsh renumbers nodes.
template <std::size_t N>
std::vector<std::array<int32_t, N>> onto(const std::vector<Eigen::Vector3d>& to, const std::vector<Eigen::Vector3d>& from,
                                         std::vector<std::array<int32_t, N>> cells) {
  auto key = [](const Eigen::Vector3d& p) {
    return std::array<long long, 3>{std::llround(p[0] * 1e9), std::llround(p[1] * 1e9), std::llround(p[2] * 1e9)};
  };
  std::map<std::array<long long, 3>, int32_t> index;
  for (std::size_t i = 0; i < to.size(); ++i) index[key(to[i])] = static_cast<int32_t>(i);
  for (auto& c : cells)
    for (auto& v : c) {
      auto it = index.find(key(from[static_cast<std::size_t>(v)]));
      v = it == index.end() ? -1 : it->second;
    }
  return cells;
}

// Writes `vtu` in every format meshio writes (and appended VTU by hand) into dir; returns the names.
std::vector<std::string> other_writers(const fs::path& vtu, const fs::path& dir) {
  const fs::path script = dir / "write.py";
  std::ofstream(script) << R"PY(
import sys, os, base64, struct, zlib, meshio, numpy as np
src, out = sys.argv[1], sys.argv[2]
m = meshio.read(src)
kind = m.cells[0].type
cells = m.cells[0].data
mat = m.cell_data["material"][0].astype(int)
names = []
def w(name, mesh, **kw):
    meshio.write(os.path.join(out, name), mesh, **kw)
    names.append(name)
plain = meshio.Mesh(m.points, [(kind, cells)], cell_data={"material": [mat]})
w("meshio_bin.vtu", plain, binary=True, compression=None)
w("meshio_zlib.vtu", plain, binary=True, compression="zlib")
w("meshio_ascii.vtu", plain, binary=False)
w("meshio.mesh", meshio.Mesh(m.points, [(kind, cells)], cell_data={"medit:ref": [mat]}))
# Gmsh keeps one physical tag per block: a block per material, 0 written as 65536 as hewmesh does.
blocks = sorted(set(mat.tolist()))
phys = [np.full((mat == b).sum(), b if b else 65536) for b in blocks]
grouped = meshio.Mesh(m.points, [(kind, cells[mat == b]) for b in blocks],
                      cell_data={"gmsh:physical": phys, "gmsh:geometrical": [np.full(len(p), i + 1) for i, p in enumerate(phys)]})
for binary in (False, True):
    w("meshio_22%s.msh" % ("b" if binary else ""), grouped, file_format="gmsh22", binary=binary)
# meshio's 4.1 writer keeps one physical tag for all blocks: one block, every cell material 5.
one = meshio.Mesh(m.points, [(kind, cells)], point_data={"gmsh:dim_tags": np.tile([3, 1], (len(m.points), 1))}, cell_data={"gmsh:physical": [np.full(len(cells), 5)], "gmsh:geometrical": [np.full(len(cells), 1)]})
for binary in (False, True):
    w("meshio_41%s_one.msh" % ("b" if binary else ""), one, file_format="gmsh", binary=binary)
# Gmsh itself: 4.1 and 2.2, ASCII and binary, converted from meshio's 2.2.
import shutil, subprocess
if shutil.which("gmsh"):
    for fmt, binary in (("msh41", False), ("msh41", True), ("msh22", True)):
        name = "gmsh_%s%s.msh" % (fmt, "b" if binary else "")
        subprocess.run(["gmsh", "-0", os.path.join(out, "meshio_22.msh"), "-format", fmt] + (["-bin"] if binary else []) +
                       ["-o", os.path.join(out, name)], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        names.append(name)
sets = {"MAT_%d" % b: [np.nonzero(mat == b)[0]] for b in blocks}
w("meshio.inp", meshio.Mesh(m.points, [(kind, cells)], cell_sets=sets))
# Appended data by hand: raw and base64, uncompressed and zlib (header and data encoded separately, as VTK does).
vtk_type = {"tetra": 10, "hexahedron": 12}[kind]
n = cells.shape[1]
arrays = [("Points", "Float64", 3, m.points.astype("<f8").tobytes()),
          ("connectivity", "Int64", 1, cells.astype("<i8").tobytes()),
          ("offsets", "Int32", 1, (np.arange(1, len(cells) + 1) * n).astype("<i4").tobytes()),
          ("types", "UInt8", 1, np.full(len(cells), vtk_type, "u1").tobytes()),
          ("material", "UInt16", 1, mat.astype("<u2").tobytes())]
for encoding in ("raw", "base64"):
    for compress in (False, True):
        blobs, tags, offset = [], [], 0
        for name, typ, comp, data in arrays:
            if compress:
                bs = 1000
                chunks = [zlib.compress(data[i:i + bs]) for i in range(0, len(data), bs)]
                last = len(data) % bs
                header = struct.pack("<%dQ" % (3 + len(chunks)), len(chunks), bs, last, *map(len, chunks))
                body = b"".join(chunks)
            else:
                header, body = struct.pack("<Q", len(data)), data
            blob = header + body if encoding == "raw" else base64.b64encode(header) + base64.b64encode(body)
            tags.append('<DataArray type="%s" Name="%s" NumberOfComponents="%d" format="appended" offset="%d"/>' % (typ, name, comp, offset))
            blobs.append(blob)
            offset += len(blob)
        xml = ('<?xml version="1.0"?>\n<!-- hand-made -->\n<VTKFile type=\'UnstructuredGrid\' version="1.0" byte_order="LittleEndian" header_type="UInt64"%s>\n'
               '<UnstructuredGrid><Piece NumberOfPoints="%d" NumberOfCells="%d">\n<PointData></PointData><Points>%s</Points>\n'
               '<Cells>%s</Cells><CellData Scalars="material">%s</CellData></Piece></UnstructuredGrid>\n'
               '<AppendedData encoding="%s">\n_' % (' compressor="vtkZLibDataCompressor"' if compress else "", len(m.points), len(cells),
                                                  tags[0], "".join(tags[1:4]), tags[4], encoding))
        name = "appended_%s%s.vtu" % (encoding, "_zlib" if compress else "")
        with open(os.path.join(out, name), "wb") as f:
            f.write(xml.encode() + b"".join(blobs) + b"\n</AppendedData>\n</VTKFile>\n")
        names.append(name)
print("\n".join(names))
)PY";
  const fs::path list = dir / "names.txt";
  const std::string cmd = python() + " " + script.string() + " " + vtu.string() + " " + dir.string() + " > " +
                          list.string() + " 2> " + (dir / "err.txt").string();
  const int rc = std::system(cmd.c_str());
  std::ifstream err(dir / "err.txt");
  std::stringstream e;
  e << err.rdbuf();
  INFO(e.str());
  REQUIRE(rc == 0);
  std::vector<std::string> names;
  std::ifstream in(list);
  for (std::string l; std::getline(in, l);)
    if (!l.empty()) names.push_back(l);
  return names;
}

LabelVolume three_materials() {
  LabelVolume l(Grid::axis_aligned({9, 8, 7}, {0.7, 1.1, 1.3}, {-5, 2, 40}));
  for (int64_t z = 0; z < 7; ++z)
    for (int64_t y = 0; y < 8; ++y)
      for (int64_t x = 0; x < 9; ++x) {
        uint16_t v = z < 4 ? 1 : 0;
        if ((x - 4.0) * (x - 4.0) + (y - 4.0) * (y - 4.0) + (z - 3.0) * (z - 3.0) < 5) v = 2;
        if (x >= 6 && y >= 5 && z >= 4) v = 7;
        l.at(x, y, z) = v;
      }
  return l;
}

}  // namespace

TEST_CASE("tet and hex meshes written in every format read back identically, cells in order", "[mesh_io_readers]") {
  const fs::path dir = test::scratch_dir("mesh_io_readers_roundtrip");
  TetMesh tets;
  fill(tets.vertices, tets.tets, tets.materials);
  HexMesh hexes;
  fill(hexes.vertices, hexes.hexes, hexes.materials);
  for (const char* ext : {".vtu", ".msh", ".mesh", ".inp"}) {
    INFO(ext);
    const fs::path t = dir / (std::string("t") + ext), h = dir / (std::string("h") + ext);
    io::write_tet_mesh(tets, t);
    io::write_hex_mesh(hexes, h);
    const TetMesh rt = io::read_tet_mesh(t);
    CHECK(rt.vertices == tets.vertices);
    CHECK(rt.tets == tets.tets);
    CHECK(rt.materials == tets.materials);
    const io::VolumeMeshFile rh = io::read_volume_mesh(h);
    REQUIRE(rh.hexahedral);
    CHECK(rh.hexes.vertices == hexes.vertices);
    CHECK(rh.hexes.hexes == hexes.hexes);
    CHECK(rh.hexes.materials == hexes.materials);
  }
}

TEST_CASE("sparse tags in any order and *ELSET GENERATE give the cells in tag order", "[mesh_io_readers]") {
  const fs::path dir = test::scratch_dir("mesh_io_readers_tags");
  std::ofstream(dir / "a.msh") << "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Comments\nanything $Nodes\n$EndComments\n"
                                  "$Nodes\n5\n40 0 0 1\n10 0 0 0\n30 0 1 0\n20 1 0 0\n50 1 1 1\n$EndNodes\n"
                                  "$Elements\n3\n9 4 2 65536 1 10 20 30 40\n3 2 2 5 1 10 20 30\n7 4 2 5 2 20 30 40 50\n$EndElements\n";
  const TetMesh m = io::read_tet_mesh(dir / "a.msh");
  REQUIRE(m.tets.size() == 2);
  CHECK(m.vertices[0] == Eigen::Vector3d(0, 0, 0));  // nodes in tag order: 10, 20, 30, 40, 50
  CHECK(m.vertices[3] == Eigen::Vector3d(0, 0, 1));
  CHECK(m.tets[0] == std::array<int32_t, 4>{1, 2, 3, 4});  // tag 7 before tag 9; the triangle is skipped
  CHECK(m.tets[1] == std::array<int32_t, 4>{0, 1, 2, 3});
  CHECK(m.materials == std::vector<uint16_t>{5, 0});

  std::ofstream(dir / "a.inp") << "** comment\n*HEADING\n*anything at all\n*NODE, NSET=ALL\n7, 0., 0., 0.\n3, 1.0, 0, 0\n"
                                  "5, 0, 1.0e+00, 0\n9, 0, 0, 1\n*ELEMENT, TYPE=C3D4\n20, 7, 3, 5,\n 9\n10, 3, 5, 9, 7\n"
                                  "*ELEMENT, TYPE=S3, ELSET=SKIN\n1, 7, 3, 5\n*Elset, elset=mat_4, generate\n10, 20, 10\n";
  const TetMesh a = io::read_tet_mesh(dir / "a.inp");
  REQUIRE(a.tets.size() == 2);
  CHECK(a.vertices[0] == Eigen::Vector3d(1, 0, 0));  // nodes in number order: 3, 5, 7, 9
  CHECK(a.tets[0] == std::array<int32_t, 4>{0, 1, 3, 2});
  CHECK(a.tets[1] == std::array<int32_t, 4>{2, 0, 1, 3});
  CHECK(a.materials == std::vector<uint16_t>{4, 4});
}

TEST_CASE("files from meshio and appended VTU by hand read to the same tets and hexes", "[mesh_io_readers][readers]") {
  if (std::system((python() + " -c 'import meshio' 2>/dev/null").c_str()) != 0) HEWMESH_SKIP("meshio is not installed");
  const fs::path dir = test::scratch_dir("mesh_io_readers_meshio");
  const LabelVolume labels = three_materials();
  TetMesh tets = mesh::dual_contour_tet(labels);
  HexMesh hexes = mesh::dual_contour_hex(labels);
  for (bool hex : {false, true}) {
    const fs::path ours = dir / (hex ? "hex.vtu" : "tet.vtu");
    hex ? io::write_hex_mesh(hexes, ours) : io::write_tet_mesh(tets, ours);
    const fs::path sub = dir / (hex ? "hex" : "tet");
    fs::create_directories(sub);
    const auto names = other_writers(ours, sub);
    CHECK(names.size() >= 13);  // 16 with gmsh
    for (const auto& name : names) {
      INFO((hex ? "hex " : "tet ") << name);
      const io::VolumeMeshFile r = io::read_volume_mesh(sub / name);
      REQUIRE(r.hexahedral == hex);
      const auto& v = hex ? r.hexes.vertices : r.tets.vertices;
      const auto& v0 = hex ? hexes.vertices : tets.vertices;
      REQUIRE(v.size() == v0.size());
      const bool gmsh = name.rfind("gmsh_", 0) == 0;  // Gmsh renumbers the nodes; the others keep them
      if (!gmsh) CHECK(max_distance(v, v0) < 1e-9);  // meshio's ascii VTU keeps 12 digits, the others all 17
      auto expected = hex ? hexes.materials : tets.materials;
      if (name.find("_one") != std::string::npos) std::fill(expected.begin(), expected.end(), uint16_t{5});
      if (hex) CHECK(cell_set(onto(v0, v, r.hexes.hexes), r.hexes.materials) == cell_set(hexes.hexes, expected));
      else CHECK(cell_set(onto(v0, v, r.tets.tets), r.tets.materials) == cell_set(tets.tets, expected));
      if (name.find(".msh") == std::string::npos) {  // the others keep the cell order too
        if (hex) CHECK(r.hexes.hexes == hexes.hexes);
        else CHECK(r.tets.tets == tets.tets);
      }
    }
  }
}
