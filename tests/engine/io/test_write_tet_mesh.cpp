// Tet mesh exports: our own readers give the mesh back exactly, Debian's meshio reads every format with
// the same counts and materials, gmsh opens the .msh, and each material's boundary surface encloses its
// volume.
#include <hewmesh/error.h>
#include <hewmesh/mesh/dual_contour_tet.h>
#include <hewmesh/mesh/material_surfaces.h>
#include <hewmesh/io/mesh_io.h>
#include <hewmesh/io/surface_io.h>

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>

#include "test_support.h"

using namespace hewmesh;
namespace fs = std::filesystem;

namespace {

// Three materials (a slab, a ball in it, a separate cube) on an anisotropic grid with an offset.
TetMesh sample_mesh() {
  LabelVolume l(Grid::axis_aligned({12, 10, 9}, {0.7, 1.1, 1.3}, {-5, 2, 40}));
  for (int64_t z = 0; z < 9; ++z)
    for (int64_t y = 0; y < 10; ++y)
      for (int64_t x = 0; x < 12; ++x) {
        const double r2 = (x - 5.0) * (x - 5.0) + (y - 5.0) * (y - 5.0) + (z - 4.0) * (z - 4.0);
        uint16_t v = z < 6 ? 1 : 0;
        if (r2 < 7) v = 2;
        if (x >= 9 && y >= 7 && z >= 6) v = 7;
        l.at(x, y, z) = v;
      }
  return mesh::dual_contour_tet(l);
}

std::map<uint16_t, int64_t> material_counts(const TetMesh& m) {
  std::map<uint16_t, int64_t> c;
  for (auto v : m.materials) c[v]++;
  return c;
}

// Runs a command, returns its exit code and stdout.
int run(const std::string& cmd, std::string& out) {
  out.clear();
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int rc = pclose(p);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// The last non-empty line (readers may print warnings before it).
std::string last_line(const std::string& s) {
  auto e = s.find_last_not_of("\n");
  if (e == std::string::npos) return "";
  auto b = s.rfind('\n', e);
  return s.substr(b == std::string::npos ? 0 : b + 1, e + 1 - (b == std::string::npos ? 0 : b + 1));
}

std::string python() {
  const char* p = std::getenv("HEWMESH_PYTHON");
  return p && *p ? p : "/usr/bin/python3";
}

bool have_meshio() {
  std::string out;
  return run(python() + " -c 'import meshio'", out) == 0;
}

}  // namespace

TEST_CASE("VTU and Medit files read back to the same vertices, tets and materials", "[export]") {
  const TetMesh m = sample_mesh();
  const fs::path dir = test::scratch_dir("tet_roundtrip");
  for (const char* name : {"m.vtu", "m.mesh"}) {
    INFO(name);
    io::write_tet_mesh(m, dir / name);
    const TetMesh r = io::read_tet_mesh(dir / name);
    REQUIRE(r.vertices.size() == m.vertices.size());
    REQUIRE(r.tets == m.tets);
    REQUIRE(r.materials == m.materials);
    double err = 0;
    for (std::size_t i = 0; i < m.vertices.size(); ++i) err = std::max(err, (r.vertices[i] - m.vertices[i]).norm());
    CHECK(err == 0.0);  // binary doubles / shortest round-trip decimal
  }
}

TEST_CASE("an unknown mesh extension and a corrupt VTU are refused with clear errors", "[export]") {
  const TetMesh m = sample_mesh();
  const fs::path dir = test::scratch_dir("tet_bad");
  CHECK_THROWS_WITH(io::write_tet_mesh(m, dir / "m.xyz"), Catch::Contains("expected .vtu"));
  CHECK_FALSE(fs::exists(dir / "m.xyz"));
  std::ofstream(dir / "bad.vtu") << "<VTKFile type=\"PolyData\"></VTKFile>";
  CHECK_THROWS_WITH(io::read_tet_mesh(dir / "bad.vtu"), Catch::Contains("UnstructuredGrid"));
  CHECK_THROWS_AS(io::read_tet_mesh(dir / "missing.vtu"), Error);
}

TEST_CASE("each material's boundary surface is closed and encloses the material's volume", "[export]") {
  const TetMesh m = sample_mesh();
  std::map<uint16_t, double> vol;
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    const auto& q = m.tets[t];
    const auto &a = m.vertices[static_cast<std::size_t>(q[0])], &b = m.vertices[static_cast<std::size_t>(q[1])],
               &c = m.vertices[static_cast<std::size_t>(q[2])], &d = m.vertices[static_cast<std::size_t>(q[3])];
    vol[m.materials[t]] += (b - a).dot((c - a).cross(d - a)) / 6;
  }
  const auto surfaces = mesh::material_surfaces(m);
  REQUIRE(surfaces.size() == 3);
  for (const auto& s : surfaces) {
    double enclosed = 0;
    std::map<std::pair<int32_t, int32_t>, int> half;
    for (const auto& t : s.triangles) {
      const auto &a = s.vertices[static_cast<std::size_t>(t[0])], &b = s.vertices[static_cast<std::size_t>(t[1])],
                 &c = s.vertices[static_cast<std::size_t>(t[2])];
      enclosed += a.dot(b.cross(c)) / 6;
      for (int k = 0; k < 3; ++k) half[{t[static_cast<std::size_t>(k)], t[static_cast<std::size_t>((k + 1) % 3)]}]++;
    }
    INFO("material " << s.material);
    CHECK(enclosed == Approx(vol[s.material]).epsilon(1e-9));
    for (const auto& [e, n] : half) {
      REQUIRE(n == 1);
      REQUIRE(half.count({e.second, e.first}) == 1);
    }
  }
}

TEST_CASE("meshio reads every tet format and surface format with the same counts and materials", "[export][readers]") {
  if (!have_meshio()) HEWMESH_SKIP("python3-meshio is not installed (apt-get install python3-meshio)");
  const TetMesh m = sample_mesh();
  const fs::path dir = test::scratch_dir("tet_meshio");
  const auto counts = material_counts(m);
  std::string expect;
  for (const auto& [mat, n] : counts) expect += std::to_string(mat) + ":" + std::to_string(n) + " ";
  const char* script = R"PY(
import sys, collections, meshio, numpy as np
path, key = sys.argv[1], sys.argv[2]
m = meshio.read(path)
tets = [i for i, c in enumerate(m.cells) if c.type == "tetra"]
n = sum(len(m.cells[i].data) for i in tets)
if key == "sets":
    mats = collections.Counter()
    for name, blocks in m.cell_sets.items():
        for i in tets:
            if i < len(blocks) and blocks[i] is not None:
                mats[int(name.split("_")[1])] += len(blocks[i])
else:
    mats = collections.Counter()
    for i in tets:
        mats.update(int(v) for v in m.cell_data[key][i])
# every tet positively oriented
p = m.points
vol = 0.0
for i in tets:
    c = m.cells[i].data
    a, b, cc, d = p[c[:, 0]], p[c[:, 1]], p[c[:, 2]], p[c[:, 3]]
    v = np.einsum("ij,ij->i", b - a, np.cross(cc - a, d - a))
    assert (v > 0).all(), "inverted tet"
print(len(m.points), n, " ".join(f"{k}:{mats[k]}" for k in sorted(mats)))
)PY";
  std::ofstream(dir / "read.py") << script;
  const std::map<std::string, std::string> formats{
      {"m.vtu", "material"}, {"m.msh", "gmsh:physical"}, {"m.mesh", "medit:ref"}, {"m.inp", "sets"}};
  for (const auto& [name, key] : formats) {
    io::write_tet_mesh(m, dir / name);
    std::string out;
    const int rc = run(python() + " " + (dir / "read.py").string() + " " + (dir / name).string() + " " + key, out);
    INFO(name << ": " << out);
    REQUIRE(rc == 0);
    CHECK(last_line(out) == std::to_string(m.vertices.size()) + " " + std::to_string(m.tets.size()) + " " +
                                expect.substr(0, expect.size() - 1));
  }
  const char* surf = R"PY(
import sys, meshio
m = meshio.read(sys.argv[1])
print(sum(len(c.data) for c in m.cells if c.type == "triangle"))
)PY";
  std::ofstream(dir / "surf.py") << surf;
  for (const auto& s : mesh::material_surfaces(m))
    for (const char* ext : {".stl", ".ply", ".obj"}) {
      const fs::path f = dir / ("material_" + std::to_string(s.material) + ext);
      io::write_surface(s, f);
      std::string out;
      const int rc = run(python() + " " + (dir / "surf.py").string() + " " + f.string(), out);
      INFO(f << ": " << out);
      REQUIRE(rc == 0);
      CHECK(last_line(out) == std::to_string(s.triangles.size()));
    }
}

TEST_CASE("gmsh opens the written .msh and finds all its tetrahedra", "[export][readers]") {
  std::string out;
  if (run("command -v gmsh", out) != 0) HEWMESH_SKIP("gmsh is not installed (apt-get install gmsh)");
  const TetMesh m = sample_mesh();
  const fs::path dir = test::scratch_dir("tet_gmsh");
  io::write_tet_mesh(m, dir / "m.msh");
  const int rc = run("gmsh -check " + (dir / "m.msh").string(), out);
  INFO(out);
  REQUIRE(rc == 0);
  CHECK(out.find("Error") == std::string::npos);
  CHECK(out.find(std::to_string(m.tets.size()) + " elements") != std::string::npos);
  CHECK(out.find(std::to_string(m.vertices.size()) + " nodes") != std::string::npos);
}
