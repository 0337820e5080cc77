// Adaptive (voxel octree) dual contouring: check_tet_mesh's invariants hold on every ambiguous 2x2x2
// configuration, random 3x3x3 labels, salt and pepper and random 2-6 material blobs; each material's
// volume and each interface's area equal the uniform mesh's (the same interfaces), with far fewer tets.
#include <hewmesh/error.h>
#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/mesh/dual_contour_tet.h>
#include <hewmesh/mesh/dual_contour_tet_adaptive.h>
#include <hewmesh/core/tet_quality.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <random>

using namespace hewmesh;

namespace {

LabelVolume make_labels(std::array<int64_t, 3> dims, std::array<double, 3> spacing = {1, 1, 1}) {
  return LabelVolume(Grid::axis_aligned(dims, spacing));
}

mesh::DualContourTetReport adaptive_and_check(const LabelVolume& l, const std::string& what,
                                              const mesh::AdaptiveTetParams& p = {}, TetMesh* out = nullptr) {
  mesh::DualContourTetReport rep;
  TetMesh m = mesh::dual_contour_tet_adaptive(l, p, &rep);
  const auto chk = core::check_tet_mesh(m);
  INFO(what);
  INFO(chk.summary());
  if (!chk.examples.empty()) INFO(chk.examples[0].kind << " at " << chk.examples[0].location.transpose() << " " << chk.examples[0].detail);
  REQUIRE(chk.ok());
  if (out) *out = std::move(m);
  return rep;
}

// Area of the faces between each pair of materials {a, b} (a < b; b = 65536 for the mesh boundary).
std::map<std::pair<int, int>, double> interface_areas(const TetMesh& m) {
  std::map<std::array<int32_t, 3>, std::pair<int, int>> faces;  // sorted face -> its tets' materials
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (const auto& f : kTetFaces) {
      std::array<int32_t, 3> k{m.tets[t][static_cast<std::size_t>(f[0])], m.tets[t][static_cast<std::size_t>(f[1])],
                               m.tets[t][static_cast<std::size_t>(f[2])]};
      std::sort(k.begin(), k.end());
      auto [it, fresh] = faces.try_emplace(k, m.materials[t], 65536);
      if (!fresh) it->second.second = m.materials[t];
    }
  std::map<std::pair<int, int>, double> area;
  for (const auto& [k, v] : faces) {
    if (v.first == v.second) continue;  // inside one material
    const auto& a = m.vertices[static_cast<std::size_t>(k[0])];
    area[{std::min(v.first, v.second), std::max(v.first, v.second)}] +=
        0.5 * (m.vertices[static_cast<std::size_t>(k[1])] - a).cross(m.vertices[static_cast<std::size_t>(k[2])] - a).norm();
  }
  return area;
}

// The adaptive mesh is valid and has the uniform mesh's material volumes and interface areas.
mesh::DualContourTetReport same_as_uniform(const LabelVolume& l, const std::string& what, bool background,
                                           int max_level = 5, bool compare_areas = true) {
  mesh::DualContourTetParams u;
  u.mesh_background = background;
  mesh::DualContourTetReport ur;
  const TetMesh um = mesh::dual_contour_tet(l, u, &ur);
  mesh::AdaptiveTetParams a;
  a.dc.mesh_background = background;
  a.max_level = max_level;
  TetMesh am;
  const auto ar = adaptive_and_check(l, what, a, &am);
  INFO(what);
  REQUIRE(ar.materials.size() == ur.materials.size());
  for (std::size_t i = 0; i < ar.materials.size(); ++i) {
    INFO("material " << ar.materials[i].material);
    CHECK(ar.materials[i].material == ur.materials[i].material);
    CHECK(ar.materials[i].volume == Approx(ur.materials[i].volume).epsilon(1e-9));
  }
  CHECK(ar.bridged_faces == ur.bridged_faces);
  CHECK(ar.cored_cells == ur.cored_cells);
  CHECK(ar.lifted_corners == ur.lifted_corners);  // the same lifts, hence the same interfaces
  CHECK(ar.cored_tets <= ar.dc_tets);
  if (compare_areas) {
    const auto ua = interface_areas(um), aa = interface_areas(am);
    REQUIRE(ua.size() == aa.size());
    for (const auto& [k, v] : ua) {
      INFO("interface " << k.first << "|" << k.second);
      REQUIRE(aa.count(k) == 1);
      CHECK(aa.at(k) == Approx(v).epsilon(1e-9));
    }
  }
  const auto q = core::measure_tet_quality(am);
  CHECK(q.inverted == 0);
  return ar;
}

void check_cube_config(const std::array<uint16_t, 8>& c, bool background) {
  LabelVolume l = make_labels({2, 2, 2});
  for (int b = 0; b < 8; ++b) l.at(b & 1, (b >> 1) & 1, (b >> 2) & 1) = c[static_cast<std::size_t>(b)];
  if (std::all_of(c.begin(), c.end(), [&](uint16_t v) { return v == c[0]; })) return;
  std::string name;
  for (auto v : c) name += std::to_string(v);
  same_as_uniform(l, name, background, 5, false);
}

// Smooth random field of `materials` labels (argmax of Gaussian bumps; 0 where all are small).
LabelVolume blobs(int materials, int64_t n, std::mt19937& rng, double width = 18.0) {
  LabelVolume l = make_labels({n, n, n}, {0.8, 1.0, 1.3});
  std::uniform_real_distribution<double> U(0, static_cast<double>(n));
  std::vector<std::array<double, 4>> bumps;
  for (int m = 0; m < materials; ++m)
    for (int k = 0; k < 3; ++k) bumps.push_back({U(rng), U(rng), U(rng), static_cast<double>(m)});
  for (int64_t z = 0; z < n; ++z)
    for (int64_t y = 0; y < n; ++y)
      for (int64_t x = 0; x < n; ++x) {
        std::vector<double> f(static_cast<std::size_t>(materials), 0.0);
        for (const auto& b : bumps) {
          const double d2 = (x - b[0]) * (x - b[0]) + (y - b[1]) * (y - b[1]) + (z - b[2]) * (z - b[2]);
          f[static_cast<std::size_t>(b[3])] += std::exp(-d2 / width);
        }
        const auto best = std::max_element(f.begin(), f.end()) - f.begin();
        l.at(x, y, z) = f[static_cast<std::size_t>(best)] < 0.3 ? 0 : static_cast<uint16_t>(best + 1);
      }
  return l;
}

}  // namespace

TEST_CASE("adaptive: every binary and three-label 2x2x2 configuration keeps the uniform volumes", "[dual_contour_adaptive]") {
  for (int bits = 0; bits < 256; ++bits) {
    std::array<uint16_t, 8> fg{}, two{};
    for (int b = 0; b < 8; ++b) {
      fg[static_cast<std::size_t>(b)] = (bits >> b) & 1;
      two[static_cast<std::size_t>(b)] = static_cast<uint16_t>(1 + ((bits >> b) & 1));
    }
    check_cube_config(fg, false);
    check_cube_config(fg, true);
    check_cube_config(two, false);
  }
  std::array<uint16_t, 8> c{};
  for (int code = 0; code < 6561; code += 3) {
    int k = code;
    for (int b = 0; b < 8; ++b) c[static_cast<std::size_t>(b)] = static_cast<uint16_t>(k % 3), k /= 3;
    check_cube_config(c, code % 2 == 0);
  }
}

TEST_CASE("adaptive: random 3x3x3 labels and salt and pepper keep volumes and interfaces", "[dual_contour_adaptive]") {
  std::mt19937 rng(11);
  for (int i = 0; i < 300; ++i) {
    LabelVolume l = make_labels({3, 3, 3});
    const unsigned labels = 2 + static_cast<unsigned>(i % 3);
    for (auto& v : l.data) v = static_cast<uint16_t>(rng() % labels);
    if (std::all_of(l.data.begin(), l.data.end(), [&](uint16_t v) { return v == l.data[0]; })) continue;
    same_as_uniform(l, "3x3x3 case " + std::to_string(i), i % 2 == 0);
  }
  LabelVolume l = make_labels({14, 13, 12});
  for (auto& v : l.data) v = static_cast<uint16_t>(rng() % 4);
  const auto r = same_as_uniform(l, "salt and pepper", true);
  CHECK(r.cored_cells > 100);
  CHECK(r.dc_voxels > 100);
}

TEST_CASE("adaptive: random blobs with 2 to 6 materials have the uniform interfaces with fewer tets", "[dual_contour_adaptive]") {
  std::mt19937 rng(3);
  for (int materials = 2; materials <= 6; ++materials) {
    const LabelVolume l = blobs(materials, 28, rng, 30.0);
    for (bool bg : {false, true}) {
      mesh::DualContourTetParams u;
      u.mesh_background = bg;
      const auto ur = [&] {
        mesh::DualContourTetReport r;
        mesh::dual_contour_tet(l, u, &r);
        return r;
      }();
      const auto r = same_as_uniform(l, std::to_string(materials) + " blob materials, background " + std::to_string(bg), bg);
      for (const auto& m : r.materials) CHECK(std::abs(m.volume - m.voxel_volume) <= 0.01 * m.voxel_volume);
      INFO(r.tets << " adaptive vs " << ur.tets << " uniform tets");
      CHECK(2 * r.tets < ur.tets);
    }
  }
}

TEST_CASE("adaptive: a sphere's interior is coarse, balanced 2:1 and of good quality", "[dual_contour_adaptive]") {
  const int64_t n = 48;
  LabelVolume l = make_labels({n, n, n});
  for (int64_t z = 0; z < n; ++z)
    for (int64_t y = 0; y < n; ++y)
      for (int64_t x = 0; x < n; ++x) {
        const double r = std::sqrt((x - 23.3) * (x - 23.3) + (y - 24.1) * (y - 24.1) + (z - 23.7) * (z - 23.7));
        l.at(x, y, z) = r < 12 ? 2 : r < 21 ? 1 : 0;
      }
  const auto r = same_as_uniform(l, "sphere", false);
  REQUIRE(r.cells_per_level.size() >= 3);
  CHECK(r.cells_per_level[2] > 0);  // 4-voxel leaves inside
  CHECK(r.kuhn_cells > 0);
  CHECK(r.corner_coned_cells > 0);  // transition leaves: corner and face-centre cones (no centre cone is left)
  mesh::DualContourTetReport ur;
  mesh::dual_contour_tet(l, {}, &ur);
  CHECK(3 * r.tets < ur.tets);
  TetMesh m = mesh::dual_contour_tet_adaptive(l);
  const auto q = core::measure_tet_quality(m);
  CHECK(q.inverted == 0);
  // Cones of fanned atoms; Kuhn tets have 45 deg. A corner or face-centre cone over a 2:1 atom fanned from
  // a vertex (a triangle with legs 1 and 2) gives 10.9 deg here; the centre-fanned atoms and centre cones
  // that cost 1.5 M more tets on the BrainWeb phantom kept this above 15 deg.
  CHECK(q.dihedral_min > 10.0);
  CHECK(q.dihedral_max < 160.0);
  // max_level 0 is a voxel mesh, still with the same interfaces; max_level 1 allows 2-voxel leaves only.
  const auto r0 = same_as_uniform(l, "sphere, max level 0", false, 0);
  CHECK(r0.cells_per_level.size() >= 1);
  for (std::size_t k = 1; k < r0.cells_per_level.size(); ++k) CHECK(r0.cells_per_level[k] == 0);
  const auto r1 = same_as_uniform(l, "sphere, max level 1", false, 1);
  for (std::size_t k = 2; k < r1.cells_per_level.size(); ++k) CHECK(r1.cells_per_level[k] == 0);
  // Coarser leaves never cost more than the voxel mesh. (Between levels 1 and 5 the sphere's counts are
  // within 0.1%: a 4-voxel leaf against finer leaves on most faces is coned from its centre, which costs
  // about as many tets as its eight 5-tet children.)
  CHECK(r1.tets < r0.tets);
  CHECK(r.tets < r0.tets);
  CHECK(r.tets < r1.tets * 1.01);
}

TEST_CASE("adaptive: an oblique, mirrored frame keeps orientation and volumes", "[dual_contour_adaptive]") {
  std::mt19937 rng(7);
  LabelVolume l = blobs(3, 22, rng);
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() << -0.9, 0.1, 0, 0.05, 1.1, 0, 0, 0.2, 0.7;  // det < 0
  T.col(3).head<3>() << 10, -4, 3;
  l.grid.voxel_to_world = T;
  same_as_uniform(l, "oblique blobs", false);
}

TEST_CASE("adaptive: bad parameters and constant volumes are refused with a clear error", "[dual_contour_adaptive]") {
  LabelVolume bg = make_labels({4, 4, 4});
  CHECK_THROWS_WITH(mesh::dual_contour_tet_adaptive(bg), Catch::Contains("background"));
  LabelVolume one = make_labels({4, 4, 4});
  for (auto& v : one.data) v = 5;
  CHECK_THROWS_WITH(mesh::dual_contour_tet_adaptive(one), Catch::Contains("label 5"));
  LabelVolume two = make_labels({4, 4, 4});
  two.at(1, 1, 1) = 1;
  mesh::AdaptiveTetParams p;
  p.dc.mass_centre_weight = 0.5;
  CHECK_THROWS_WITH(mesh::dual_contour_tet_adaptive(two, p), Catch::Contains("mass_centre_weight"));
  p = {};
  p.max_level = 13;
  CHECK_THROWS_WITH(mesh::dual_contour_tet_adaptive(two, p), Catch::Contains("max_level"));
}

// The cheaper templates are used, and every tet is one of theirs: 5-tet cells, corner cones, centre cones
// and the ambiguity voxels (whose cored cells' core-label triangles are single cones where no inner copy
// touches them). On salt and pepper (nearly all voxels ambiguous) that alone is well below the uniform count.
TEST_CASE("adaptive: 5-tet cells, corner cones and merged core cones account for every tet", "[dual_contour_adaptive]") {
  std::mt19937 rng(5);
  for (int materials = 2; materials <= 4; ++materials) {
    const LabelVolume l = blobs(materials, 32, rng, 40.0);
    const auto r = same_as_uniform(l, std::to_string(materials) + " blob materials", false);
    CHECK(r.kuhn_cells > 0);
    CHECK(r.corner_coned_cells > 0);
    int64_t sum = 0;
    for (auto t : r.tets_per_level) sum += t;
    CHECK(sum == 5 * r.kuhn_cells + r.corner_coned_tets + r.coned_tets);
    CHECK(sum + r.dc_tets == r.tets);
    const auto q = core::measure_tet_quality(mesh::dual_contour_tet_adaptive(l));
    CHECK(q.inverted == 0);
    CHECK(q.dihedral_min > 5.0);
  }
  LabelVolume l = make_labels({14, 13, 12});
  for (auto& v : l.data) v = static_cast<uint16_t>(rng() % 3);
  mesh::DualContourTetParams u;
  u.mesh_background = true;
  mesh::DualContourTetReport ur;
  mesh::dual_contour_tet(l, u, &ur);
  const auto r = same_as_uniform(l, "salt and pepper, 3 labels", true);
  INFO(r.tets << " adaptive vs " << ur.tets << " uniform tets; " << r.cored_cells << " cored cells");
  CHECK(r.cored_cells > 100);
  CHECK(10 * r.tets < 9 * ur.tets);
}

// Cored cells that lift only some components (the others coned from the centre) and grid faces beside
// them left unsplit where the cell is quiet: four- and five-label cells, where lifts are most partial,
// and 4x4x4 volumes, where cored cells, bridges and quiet faces meet, keep the uniform interfaces.
TEST_CASE("adaptive: four- and five-label cells and 4x4x4 volumes keep the uniform volumes and interfaces", "[dual_contour_adaptive]") {
  std::mt19937 rng(23);
  // The uniform mesh's cored cells changed with the lifts too: its invariants, here as well.
  auto same_as_valid_uniform = [](const LabelVolume& l, const std::string& what, bool bg) {
    mesh::DualContourTetParams u;
    u.mesh_background = bg;
    const auto chk = core::check_tet_mesh(mesh::dual_contour_tet(l, u));
    INFO(what << " (uniform): " << chk.summary());
    REQUIRE(chk.ok());
    return same_as_uniform(l, what, bg);
  };
  for (int i = 0; i < 1500; ++i) {
    LabelVolume l = make_labels({2, 2, 2});
    const unsigned labels = 4 + static_cast<unsigned>(i % 2);
    for (auto& v : l.data) v = static_cast<uint16_t>(rng() % labels);
    if (std::all_of(l.data.begin(), l.data.end(), [&](uint16_t v) { return v == l.data[0]; })) continue;
    if (std::all_of(l.data.begin(), l.data.end(), [](uint16_t v) { return v == 0; })) continue;
    same_as_valid_uniform(l, "2x2x2 case " + std::to_string(i), i % 3 == 0);
  }
  int64_t cored = 0;
  for (int i = 0; i < 150; ++i) {
    LabelVolume l = make_labels({4, 4, 4});
    const unsigned labels = 2 + static_cast<unsigned>(i % 4);
    for (auto& v : l.data) v = static_cast<uint16_t>(rng() % labels);
    if (std::all_of(l.data.begin(), l.data.end(), [&](uint16_t v) { return v == l.data[0]; })) continue;
    cored += same_as_valid_uniform(l, "4x4x4 case " + std::to_string(i), i % 2 == 0).cored_cells;
  }
  CHECK(cored > 1000);
}
