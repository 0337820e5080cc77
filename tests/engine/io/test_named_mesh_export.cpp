// Tissue names in every mesh format: our readers still read the files back, meshio reads the names,
// tags and interface faces of each format, gmsh opens the .msh and lists its physical names, and
// SimNIBS numbering gives SimNIBS's tags (volumes and surfaces) in Gmsh 4.1 and in the 2.2 layout
// SimNIBS's reader takes.
#include <hewmesh/error.h>
#include <hewmesh/io/mesh_io.h>
#include <hewmesh/io/tissue_table_io.h>
#include <hewmesh/mesh/dual_contour_tet.h>
#include <hewmesh/mesh/dual_contour_hex.h>

#include <catch2/catch.hpp>
#include <fmt/format.h>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "test_support.h"

using namespace hewmesh;
namespace fs = std::filesystem;

namespace {

// A slab (scalp) with a ball in it (GM) and a separate cube (eyes) on an anisotropic grid.
LabelVolume sample_labels() {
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
  return l;
}

core::TissueTable sample_table() {
  return io::parse_tissue_table("1 scalp #ffcc99\n2 \"Grey matter\"\n7 eyes\n", "sample.txt");
}

// Interface faces counted directly: (a, b) with a < b, b = 65536 for the boundary.
template <class Cells, class Faces>
std::map<std::pair<int, int>, int64_t> count_interfaces(const Cells& cells, const std::vector<uint16_t>& materials,
                                                        const Faces& local) {
  std::map<std::vector<int32_t>, std::vector<std::size_t>> owners;
  for (std::size_t c = 0; c < cells.size(); ++c)
    for (const auto& f : local) {
      std::vector<int32_t> v;
      for (int k : f) v.push_back(cells[c][static_cast<std::size_t>(k)]);
      std::sort(v.begin(), v.end());
      owners[v].push_back(c);
    }
  std::map<std::pair<int, int>, int64_t> n;
  for (const auto& [v, cs] : owners) {
    if (cs.size() == 1) ++n[{materials[cs[0]], 65536}];
    else if (materials[cs[0]] != materials[cs[1]])
      ++n[{std::min(materials[cs[0]], materials[cs[1]]), std::max(materials[cs[0]], materials[cs[1]])}];
  }
  return n;
}

int run(const std::string& cmd, std::string& out) {
  out.clear();
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int rc = pclose(p);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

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

std::string slurp(const fs::path& f) {
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// meshio's view of a file, one line: the names of field_data with their values, then per cell type the
// count by tag ("tetra 1:n 2:m; triangle 1:k ...") and, for Abaqus, the size of each cell set.
const char* kMeshioSummary = R"PY(
import sys, collections, meshio
m = meshio.read(sys.argv[1])
key = sys.argv[2]
out = []
out.append("fields " + ",".join(f"{k}={'/'.join(str(int(x)) for x in v.ravel())}" for k, v in sorted(m.field_data.items())))
for i, c in enumerate(m.cells):
    if key == "sets":
        continue
    tags = collections.Counter(int(v) for v in m.cell_data[key][i])
    out.append(c.type + " " + " ".join(f"{k}:{tags[k]}" for k in sorted(tags)))
if key == "sets":
    for name in sorted(m.cell_sets):
        out.append(f"set {name}:{sum(len(b) for b in m.cell_sets[name] if b is not None)}")
print("; ".join(out))
)PY";

std::string meshio_summary(const fs::path& file, const std::string& key, const fs::path& dir) {
  std::ofstream(dir / "summary.py") << kMeshioSummary;
  std::string out;
  const int rc = run(python() + " " + (dir / "summary.py").string() + " " + file.string() + " " + key, out);
  INFO(file << ": " << out);
  REQUIRE(rc == 0);
  return last_line(out);
}

}  // namespace

TEST_CASE("named tet meshes read back through our readers with the same tets and materials", "[export][tissues]") {
  const TetMesh m = mesh::dual_contour_tet(sample_labels());
  const fs::path dir = test::scratch_dir("named_roundtrip");
  io::MeshWriteOptions o;
  o.tissues = sample_table();
  for (const char* name : {"m.vtu", "m.mesh"}) {
    INFO(name);
    io::write_tet_mesh(m, dir / name, o);
    const TetMesh r = io::read_tet_mesh(dir / name);
    CHECK(r.tets == m.tets);
    CHECK(r.materials == m.materials);
  }
  const std::string vtu = slurp(dir / "m.vtu");
  CHECK(vtu.find("<DataArray type=\"Int32\" Name=\"Grey matter\" NumberOfTuples=\"2\" format=\"ascii\">2 3</DataArray>") !=
        std::string::npos);
  const std::string medit = slurp(dir / "m.mesh");
  CHECK(medit.find("#   2 Grey matter\n") != std::string::npos);
  CHECK(medit.find("#   1 scalp|Grey matter\n") != std::string::npos);
}

TEST_CASE("meshio reads each tissue's name and each interface's faces from every format", "[export][tissues][readers]") {
  if (!have_meshio()) HEWMESH_SKIP("python3-meshio is not installed (apt-get install python3-meshio)");
  const TetMesh m = mesh::dual_contour_tet(sample_labels());
  const auto faces = count_interfaces(m.tets, m.materials, kTetFaces);
  // scalp|GM, scalp|eyes and the boundaries of all three (the ball reaches above the slab).
  REQUIRE(faces.count({1, 2}) == 1);
  REQUIRE(faces.count({1, 7}) == 1);
  REQUIRE(faces.count({1, 65536}) == 1);
  REQUIRE(faces.count({7, 65536}) == 1);
  std::map<uint16_t, int64_t> cells;
  for (auto v : m.materials) ++cells[v];
  const fs::path dir = test::scratch_dir("named_meshio");
  io::MeshWriteOptions o;
  o.tissues = sample_table();
  for (const char* name : {"m.vtu", "m.msh", "m.mesh", "m.inp"}) io::write_tet_mesh(m, dir / name, o);

  std::string tets = "tetra";
  for (const auto& [mat, n] : cells) tets += fmt::format(" {}:{}", mat, n);
  CHECK(meshio_summary(dir / "m.vtu", "material", dir) == "fields Grey matter=2/3,eyes=7/3,scalp=1/3; " + tets);

  // .msh: the volumes by tag and name, each interface its own triangle block numbered 1, 2, ... in (a, b) order.
  std::vector<std::string> iface;
  int number = 0;
  std::map<std::string, std::string> fields{{"Grey matter", "2/3"}, {"eyes", "7/3"}, {"scalp", "1/3"}};
  auto name_of = [](int t) { return std::string(t == 1 ? "scalp" : t == 2 ? "Grey matter" : t == 7 ? "eyes" : "outside"); };
  for (const auto& [p, n] : faces) {
    ++number;
    fields[name_of(p.first) + "|" + name_of(p.second)] = std::to_string(number) + "/2";
    iface.push_back("triangle " + std::to_string(number) + ":" + std::to_string(n));
  }
  std::vector<std::string> listed_fields;
  for (const auto& [name, v] : fields) listed_fields.push_back(name + "=" + v);
  std::string msh_expect = "fields " + listed_fields[0];
  for (std::size_t k = 1; k < listed_fields.size(); ++k) msh_expect += "," + listed_fields[k];
  for (const auto& [mat, n] : cells) msh_expect += "; tetra " + std::to_string(mat) + ":" + std::to_string(n);
  for (const auto& s : iface) msh_expect += "; " + s;
  CHECK(meshio_summary(dir / "m.msh", "gmsh:physical", dir) == msh_expect);

  std::string medit_expect = "fields ; " + tets + "; triangle";
  for (std::size_t k = 0; k < iface.size(); ++k) medit_expect += iface[k].substr(8);
  CHECK(meshio_summary(dir / "m.mesh", "medit:ref", dir) == medit_expect);

  // .inp: MAT_<m> and one set per tissue with the tissue's elements; the interface face sets.
  const std::string inp = meshio_summary(dir / "m.inp", "sets", dir);
  for (const auto& [mat, n] : cells) {
    const std::string name = mat == 1 ? "scalp" : mat == 2 ? "Grey_matter" : "eyes";
    CHECK(inp.find("set " + name + ":" + std::to_string(n)) != std::string::npos);
    CHECK(inp.find("set MAT_" + std::to_string(mat) + ":" + std::to_string(n)) != std::string::npos);
  }
  const std::string text = slurp(dir / "m.inp");
  CHECK(text.find("*Surface, type=ELEMENT, name=scalp_TO_Grey_matter\n") != std::string::npos);
  CHECK(text.find("*Surface, type=ELEMENT, name=eyes_TO_OUTSIDE\n") != std::string::npos);
  int64_t listed = 0;  // faces in the element-face sets of scalp_TO_Grey_matter
  for (int s = 1; s <= 4; ++s) {
    const std::string key = "set scalp_TO_Grey_matter_S" + std::to_string(s) + ":";
    const auto at = inp.find(key);
    if (at != std::string::npos) listed += std::stoll(inp.substr(at + key.size()));
  }
  CHECK(listed == faces.at({1, 2}));
}

TEST_CASE("gmsh opens a named .msh and lists its physical names", "[export][tissues][readers]") {
  std::string out;
  if (run("command -v gmsh", out) != 0) HEWMESH_SKIP("gmsh is not installed (apt-get install gmsh)");
  const TetMesh m = mesh::dual_contour_tet(sample_labels());
  const fs::path dir = test::scratch_dir("named_gmsh");
  io::MeshWriteOptions o;
  o.tissues = sample_table();
  io::write_tet_mesh(m, dir / "m.msh", o);
  // gmsh reads our file and writes its own: the names it lists there are the ones it understood.
  const int rc = run("gmsh -0 " + (dir / "m.msh").string() + " -format msh41 -o " + (dir / "gmsh.msh").string(), out);
  INFO(out);
  REQUIRE(rc == 0);
  CHECK(out.find("Error") == std::string::npos);
  const std::string g = slurp(dir / "gmsh.msh");
  const auto b = g.find("$PhysicalNames\n"), e = g.find("$EndPhysicalNames");
  REQUIRE(b != std::string::npos);
  std::set<std::string> names;
  std::istringstream lines(g.substr(b + 15, e - b - 15));
  std::string line;
  std::getline(lines, line);  // the count
  while (std::getline(lines, line)) names.insert(line);
  CHECK(names.count("3 1 \"scalp\"") == 1);
  CHECK(names.count("3 2 \"Grey matter\"") == 1);
  CHECK(names.count("3 7 \"eyes\"") == 1);
  CHECK(names.count("2 1 \"scalp|Grey matter\"") == 1);
  CHECK(names.count("2 2 \"scalp|eyes\"") == 1);
  CHECK(names.count("2 3 \"scalp|outside\"") == 1);
}

TEST_CASE("SimNIBS numbering gives SimNIBS's volume and surface tags, in Gmsh 4.1 and 2.2", "[export][tissues][readers]") {
  if (!have_meshio()) HEWMESH_SKIP("python3-meshio is not installed (apt-get install python3-meshio)");
  const TetMesh m = mesh::dual_contour_tet(sample_labels());
  const auto faces = count_interfaces(m.tets, m.materials, kTetFaces);
  const fs::path dir = test::scratch_dir("named_simnibs");
  io::MeshWriteOptions o;
  o.tissues = sample_table();
  o.tags = io::MeshTags::SimNIBS;
  // scalp 5, GM 2, eyes 6: GM|scalp -> 1002, scalp|eyes -> 1006, scalp's and eyes' boundaries -> 1005, 1006.
  std::map<int, int64_t> surface;
  for (const auto& [p, n] : faces) {
    const int a = p.first == 1 ? 5 : p.first == 2 ? 2 : 6;
    const std::optional<int> b = p.second == 65536 ? std::nullopt : std::optional<int>(p.second == 2 ? 2 : p.second == 7 ? 6 : 5);
    surface[core::simnibs_surface_tag(a, b)] += n;
  }
  CHECK(surface.count(1002) == 1);
  CHECK(surface.count(1005) == 1);
  CHECK(surface.count(1006) == 1);
  std::map<int, int64_t> volume;
  for (auto v : m.materials) ++volume[v == 1 ? 5 : v == 2 ? 2 : 6];
  for (const auto& [version, file] : {std::pair{io::GmshVersion::V41, "m41.msh"}, std::pair{io::GmshVersion::V22, "m22.msh"}}) {
    o.msh = version;
    io::write_tet_mesh(m, dir / file, o);
    std::string got = meshio_summary(dir / file, "gmsh:physical", dir);
    std::map<std::string, std::map<int, int64_t>> by_type;  // summed over blocks
    std::istringstream parts(got);
    std::string part;
    while (std::getline(parts, part, ';')) {
      std::istringstream words(part);
      std::string type, kv;
      words >> type;
      if (type == "fields") continue;
      while (words >> kv) by_type[type][std::stoi(kv.substr(0, kv.find(':')))] += std::stoll(kv.substr(kv.find(':') + 1));
    }
    INFO(got);
    CHECK(by_type["tetra"] == volume);
    CHECK(by_type["triangle"] == surface);
  }
  // 2.2 as SimNIBS's reader wants it: $Nodes right after the format, no $PhysicalNames, elements in
  // number order with physical = elementary tag.
  const std::string t = slurp(dir / "m22.msh");
  CHECK(t.rfind("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n", 0) == 0);
  CHECK(t.find("$PhysicalNames") == std::string::npos);
  std::istringstream in(t.substr(t.find("$Elements\n") + 10));
  std::size_t n = 0, expect_id = 1;
  in >> n;
  bool ordered = true, same_tags = true;
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t id, type, ntags, phys, elem;
    in >> id >> type >> ntags >> phys >> elem;
    ordered = ordered && id == expect_id++;
    same_tags = same_tags && ntags == 2 && phys == elem;
    std::string rest;
    std::getline(in, rest);
  }
  CHECK(ordered);
  CHECK(same_tags);
  // Without a table the labels are taken as SimNIBS tags already; a tissue without a tag is refused.
  TetMesh charm = m;
  for (auto& v : charm.materials) v = v == 7 ? 6 : v == 1 ? 5 : 2;
  io::MeshWriteOptions plain;
  plain.tags = io::MeshTags::SimNIBS;
  io::write_tet_mesh(charm, dir / "charm.msh", plain);
  CHECK(slurp(dir / "charm.msh").find("3 5 \"Scalp\"") != std::string::npos);
  io::MeshWriteOptions bad;
  bad.tags = io::MeshTags::SimNIBS;
  bad.tissues = io::parse_tissue_table("1 scalp\n2 GM\n7 lesion\n", "t.txt");
  CHECK_THROWS_WITH(io::write_tet_mesh(m, dir / "bad.msh", bad), Catch::Contains("material 7 ('lesion') has no SimNIBS tag"));
  CHECK_FALSE(fs::exists(dir / "bad.msh"));
}

TEST_CASE("named hex meshes carry quadrangle interfaces and Abaqus C3D8 face sets", "[export][tissues][readers]") {
  if (!have_meshio()) HEWMESH_SKIP("python3-meshio is not installed (apt-get install python3-meshio)");
  LabelVolume l(Grid::axis_aligned({6, 5, 4}, {1, 1, 1}));
  for (int64_t z = 0; z < 4; ++z)
    for (int64_t y = 0; y < 5; ++y)
      for (int64_t x = 0; x < 6; ++x) l.at(x, y, z) = x < 3 ? 1 : 2;
  const HexMesh h = mesh::dual_contour_hex(l);
  const auto faces = count_interfaces(h.hexes, h.materials, kHexFaces);
  const fs::path dir = test::scratch_dir("named_hex");
  io::MeshWriteOptions o;
  o.tissues = io::parse_tissue_table("1 WM\n2 GM\n", "t.txt");
  io::write_hex_mesh(h, dir / "h.msh", o);
  io::write_hex_mesh(h, dir / "h.inp", o);
  const std::string got = meshio_summary(dir / "h.msh", "gmsh:physical", dir);
  CHECK(got.find("quad 1:" + std::to_string(faces.at({1, 2}))) != std::string::npos);
  const std::string text = slurp(dir / "h.inp");
  CHECK(text.find("*Surface, type=ELEMENT, name=WM_TO_GM\n") != std::string::npos);
  // Each WM/GM face is listed once, on its WM element (x < 3: the face towards +x, Abaqus S4 of C3D8).
  CHECK(text.find("WM_TO_GM_S4, S4\n") != std::string::npos);
  const std::string sets = meshio_summary(dir / "h.inp", "sets", dir);
  CHECK(sets.find("set WM_TO_GM_S4:" + std::to_string(faces.at({1, 2}))) != std::string::npos);
}
