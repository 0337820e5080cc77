#include "hex_shapes.h"

#include <hewmesh/error.h>
#include <hewmesh/io/mesh_io.h>
#include <hewmesh/mesh/dual_contour_hex.h>
#include <hewmesh/mesh/pillow_hex.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <test_support.h>

using namespace hewmesh;

namespace {

std::string python() {
  const char* p = std::getenv("HEWMESH_PYTHON");
  return p && *p ? p : "/usr/bin/python3";
}

// meshio's view of a mesh file: "points hexes <material sum> <x sum>" as its last line of output.
std::string meshio_summary(const std::filesystem::path& file, const std::filesystem::path& dir) {
  const auto script = dir / "read.py", out = dir / "out.txt";
  std::ofstream(script) << "import sys, meshio, numpy as np\n"
                           "m = meshio.read(sys.argv[1])\n"
                           "hexes = [c for c in m.cells if c.type == 'hexahedron']\n"
                           "n = sum(len(c.data) for c in hexes)\n"
                           "keys = ['material', 'gmsh:physical', 'medit:ref']\n"
                           "mat = 0\n"
                           "for k in keys:\n"
                           "    if k in m.cell_data:\n"
                           "        mat = int(sum(int(np.sum(d)) for d in m.cell_data[k]))\n"
                           "if not any(k in m.cell_data for k in keys):\n"
                           "    mat = sum(int(name.split('_')[-1]) * sum(len(i) for i in ids) for name, ids in m.cell_sets.items())\n"
                           "print(len(m.points), n, mat, round(float(np.sum(m.points[:, 0])), 6))\n";
  const std::string cmd = python() + " " + script.string() + " " + file.string() + " > " + out.string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream in(out);
  std::stringstream s;
  s << in.rdbuf();
  INFO(s.str());
  REQUIRE(rc == 0);
  // The last line (meshio may print notes before it).
  std::string line, last;
  while (std::getline(s, line))
    if (!line.empty()) last = line;
  return last;
}

}  // namespace

TEST_CASE("meshio reads our VTU, Gmsh 4.1, Medit and Abaqus hex meshes back with the same hexes and materials",
          "[hex_mesh_io]") {
  if (std::system((python() + " -c 'import meshio' 2>/dev/null").c_str()) != 0) HEWMESH_SKIP("meshio is not installed");
  HexMesh m = mesh::dual_contour_hex(test::nested_balls(8, 3.5, 1.8));
  mesh::pillow_hex(m);
  int64_t mat_sum = 0;
  for (uint16_t x : m.materials) mat_sum += x;
  double xs = 0;
  for (const auto& p : m.vertices) xs += p[0];
  std::ostringstream want;
  want << m.vertices.size() << " " << m.hexes.size() << " " << mat_sum << " ";
  const auto dir = test::scratch_dir("hex_mesh_io");
  for (const char* ext : {".vtu", ".msh", ".mesh", ".inp"}) {
    INFO(ext);
    const auto file = dir / (std::string("mesh") + ext);
    io::write_hex_mesh(m, file);
    const std::string got = meshio_summary(file, dir);
    CHECK(got.rfind(want.str(), 0) == 0);
    CHECK(std::abs(std::stod(got.substr(got.rfind(' ') + 1)) - xs) < 1e-3);
  }
}

TEST_CASE("an unknown mesh extension is refused naming the accepted ones", "[hex_mesh_io]") {
  HexMesh m;
  CHECK_THROWS_WITH(io::write_hex_mesh(m, "out.stl"), Catch::Contains(".vtu") && Catch::Contains(".inp"));
}

TEST_CASE("hex meshes written as VTU and Medit read back with the same vertices, hexes and materials", "[hex_mesh_io]") {
  HexMesh m = mesh::dual_contour_hex(test::nested_balls(8, 3.5, 1.8));
  mesh::pillow_hex(m);
  const auto dir = test::scratch_dir("hex_mesh_read");
  for (const char* ext : {".vtu", ".mesh"}) {
    INFO(ext);
    const auto file = dir / (std::string("mesh") + ext);
    io::write_hex_mesh(m, file);
    const io::VolumeMeshFile back = io::read_volume_mesh(file);
    REQUIRE(back.hexahedral);
    const HexMesh& h = back.hexes;
    REQUIRE(h.vertices.size() == m.vertices.size());
    CHECK(h.hexes == m.hexes);
    CHECK(h.materials == m.materials);
    double err = 0;
    for (std::size_t v = 0; v < m.vertices.size(); ++v) err = std::max(err, (h.vertices[v] - m.vertices[v]).norm());
    CHECK(err == 0.0);  // shortest round-trip decimals and raw doubles are exact
    CHECK(io::read_hex_mesh(file).hexes.size() == m.hexes.size());
    CHECK_THROWS_WITH(io::read_tet_mesh(file), Catch::Contains("holds hexahedra"));
  }
}
