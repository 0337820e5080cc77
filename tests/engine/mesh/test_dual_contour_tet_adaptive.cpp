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
#include <set>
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

// --- Per-tissue sizes (params.size) --------------------------------------------------------------------
namespace {

// Nested spheres round the centre (3 inside 2 inside 1; radii in mm) on an anisotropic grid.
LabelVolume nested_spheres(std::array<int64_t, 3> dims, std::array<double, 3> spacing, std::array<double, 3> radii) {
  LabelVolume l = make_labels(dims, spacing);
  for (int64_t z = 0; z < dims[2]; ++z)
    for (int64_t y = 0; y < dims[1]; ++y)
      for (int64_t x = 0; x < dims[0]; ++x) {
        const double dx = (x - 0.47 * dims[0]) * spacing[0], dy = (y - 0.52 * dims[1]) * spacing[1], dz = (z - 0.49 * dims[2]) * spacing[2];
        const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
        l.at(x, y, z) = r < radii[2] ? 3 : r < radii[1] ? 2 : r < radii[0] ? 1 : 0;
      }
  return l;
}

// Nested boxes [lo_m, n - lo_m)³ of materials 1, 2, 3 (flat interfaces that coarse leaves can span).
LabelVolume nested_boxes(int64_t n, std::array<int64_t, 3> lo) {
  LabelVolume l = make_labels({n, n, n});
  for (int64_t z = 0; z < n; ++z)
    for (int64_t y = 0; y < n; ++y)
      for (int64_t x = 0; x < n; ++x) {
        const int64_t d = std::min({x, y, z, n - 1 - x, n - 1 - y, n - 1 - z});
        l.at(x, y, z) = d >= lo[2] ? 3 : d >= lo[1] ? 2 : d >= lo[0] ? 1 : 0;
      }
  return l;
}

// The interface surfaces as point sets: each axis-aligned interface triangle's area on each half-voxel
// square of its plane, per material pair (b = 65536 for the boundary), and the other triangles as they
// are (rounded vertices). Two meshes with equal coverage have the same interfaces, however triangulated.
struct Coverage {
  std::map<std::array<int64_t, 6>, double> flat;  // (a, b, axis, plane, square u, square v) -> area (voxel units²)
  std::multiset<std::array<int64_t, 11>> other;   // (a, b, sorted rounded vertices)
};

double polygon_area(const std::vector<Eigen::Vector2d>& p) {
  double a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& q = p[i];
    const auto& r = p[(i + 1) % p.size()];
    a += q.x() * r.y() - q.y() * r.x();
  }
  return 0.5 * std::abs(a);
}

// Sutherland-Hodgman: the part of polygon p with coordinate `axis` (0, 1) on the `keep_above` side of c.
std::vector<Eigen::Vector2d> clip(const std::vector<Eigen::Vector2d>& p, int axis, double c, bool keep_above) {
  std::vector<Eigen::Vector2d> out;
  const auto inside = [&](const Eigen::Vector2d& q) { return keep_above ? q[axis] >= c : q[axis] <= c; };
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& a = p[i];
    const auto& b = p[(i + 1) % p.size()];
    if (inside(a)) out.push_back(a);
    if (inside(a) != inside(b)) out.push_back(a + (b - a) * ((c - a[axis]) / (b[axis] - a[axis])));
  }
  return out;
}

Coverage interface_coverage(const TetMesh& m, const Grid& g) {
  std::map<std::array<int32_t, 3>, std::pair<int, int>> faces;
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (const auto& f : kTetFaces) {
      std::array<int32_t, 3> k{m.tets[t][static_cast<std::size_t>(f[0])], m.tets[t][static_cast<std::size_t>(f[1])],
                               m.tets[t][static_cast<std::size_t>(f[2])]};
      std::sort(k.begin(), k.end());
      auto [it, fresh] = faces.try_emplace(k, m.materials[t], 65536);
      if (!fresh) it->second.second = m.materials[t];
    }
  Coverage c;
  const Eigen::Vector3d h(g.spacing[0], g.spacing[1], g.spacing[2]);
  const auto round6 = [](double v) { return static_cast<int64_t>(std::llround(v * 1e6)); };
  for (const auto& [k, mats] : faces) {
    if (mats.first == mats.second) continue;
    const int64_t a = std::min(mats.first, mats.second), b = std::max(mats.first, mats.second);
    std::array<Eigen::Vector3d, 3> p;
    for (int i = 0; i < 3; ++i) p[static_cast<std::size_t>(i)] = m.vertices[static_cast<std::size_t>(k[static_cast<std::size_t>(i)])].cwiseQuotient(h);
    const Eigen::Vector3d n = (p[1] - p[0]).cross(p[2] - p[0]).normalized();
    int axis = -1;
    for (int ax = 0; ax < 3; ++ax)
      if (std::abs(std::abs(n[ax]) - 1) < 1e-12) axis = ax;
    if (axis < 0) {
      std::array<int64_t, 11> key{a, b};
      std::vector<std::array<int64_t, 3>> v;
      for (const auto& q : p) v.push_back({round6(q.x()), round6(q.y()), round6(q.z())});
      std::sort(v.begin(), v.end());
      for (int i = 0; i < 9; ++i) key[static_cast<std::size_t>(2 + i)] = v[static_cast<std::size_t>(i / 3)][static_cast<std::size_t>(i % 3)];
      c.other.insert(key);
      continue;
    }
    const int u = (axis + 1) % 3, w = (axis + 2) % 3;
    std::vector<Eigen::Vector2d> tri;
    for (const auto& q : p) tri.emplace_back(q[u], q[w]);
    double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
    for (const auto& q : tri)
      for (int i = 0; i < 2; ++i) lo[i] = std::min(lo[i], q[i]), hi[i] = std::max(hi[i], q[i]);
    for (int64_t i = static_cast<int64_t>(std::floor(2 * lo[0])); i < static_cast<int64_t>(std::ceil(2 * hi[0])); ++i)
      for (int64_t j = static_cast<int64_t>(std::floor(2 * lo[1])); j < static_cast<int64_t>(std::ceil(2 * hi[1])); ++j) {
        auto part = clip(clip(tri, 0, 0.5 * static_cast<double>(i), true), 0, 0.5 * static_cast<double>(i + 1), false);
        if (part.size() >= 3) part = clip(clip(part, 1, 0.5 * static_cast<double>(j), true), 1, 0.5 * static_cast<double>(j + 1), false);
        if (part.size() < 3) continue;
        const double area = polygon_area(part);
        if (area > 1e-12) c.flat[{a, b, axis, round6(p[0][axis]), i, j}] += area;
      }
  }
  return c;
}

void check_same_interfaces(const Coverage& x, const Coverage& y) {
  CHECK(x.other == y.other);
  std::size_t differ = 0;
  for (const auto& [k, v] : x.flat) {
    const auto it = y.flat.find(k);
    differ += it == y.flat.end() || std::abs(it->second - v) > 1e-9;
  }
  for (const auto& [k, v] : y.flat) differ += x.flat.count(k) == 0;
  CHECK(x.flat.size() == y.flat.size());
  CHECK(differ == 0);
}

const mesh::TissueSizeStats& stats_of(const mesh::DualContourTetReport& r, uint16_t material) {
  for (const auto& t : r.tissue_sizes)
    if (t.material == material) return t;
  FAIL("no size statistics for material " << material);
  return r.tissue_sizes.front();
}

mesh::AdaptiveTetParams sized(std::vector<mesh::TissueSize> sizes, double default_size = 0) {
  mesh::AdaptiveTetParams p;
  p.size.sizes = std::move(sizes);
  p.size.default_size = default_size;
  return p;
}

}  // namespace

// On nested spheres (spacing 0.9 × 1.2 × 1.0 mm, so h = 1.2 mm): GM-like shell 2 at 1.3 mm gets leaves of
// one voxel (2 h = 2.4 mm > 1.3), the core 3 at 5 mm leaves of 4 (4.8 mm), the outer shell 1 the default
// 10 mm, leaves of 8 (9.6 mm). The bound checked per tet: each edge at most the diagonal of a leaf of its
// material's cap, 2^k · |(0.9, 1.2, 1.0)|, which is at most √3 · the size asked.
TEST_CASE("adaptive sizes: each tissue's tets are no longer than its leaf diagonal and the finer tissue gets more tets", "[dual_contour_adaptive]") {
  const std::array<double, 3> sp{0.9, 1.2, 1.0};
  const LabelVolume l = nested_spheres({44, 36, 40}, sp, {19, 14, 8});
  TetMesh coarse_mesh, m;
  const auto coarse = adaptive_and_check(l, "uniform 10 mm", sized({}, 10), &coarse_mesh);
  const auto r = adaptive_and_check(l, "GM 1.3, core 5, default 10", sized({{2, 1.3}, {3, 5.0}}, 10), &m);
  const double diag = std::sqrt(sp[0] * sp[0] + sp[1] * sp[1] + sp[2] * sp[2]);
  const std::map<uint16_t, std::pair<double, int>> want{{1, {10.0, 3}}, {2, {1.3, 0}}, {3, {5.0, 2}}};
  REQUIRE(r.tissue_sizes.size() == 3);
  for (const auto& [mat, w] : want) {
    const auto& t = stats_of(r, mat);
    INFO("material " << mat);
    CHECK(t.size_asked == w.first);
    CHECK(t.level_cap == w.second);
    CHECK(t.leaf_edge == Approx(1.2 * (1 << w.second)));
    CHECK(t.leaf_edge <= t.size_asked);
    CHECK_FALSE(t.clamped);
    CHECK(t.coarsest_level <= t.level_cap);
    CHECK(t.coarsest_level >= 0);
    CHECK(t.max_edge <= diag * (1 << t.level_cap) * (1 + 1e-12));
    CHECK(t.max_edge <= std::sqrt(3.0) * t.size_asked);
    CHECK(t.mean_edge > 0);
    CHECK(t.mean_edge <= t.max_edge);
  }
  // Recount from the mesh: every tet of each material within its bound, and the counts agree.
  std::map<uint16_t, int64_t> tets;
  for (std::size_t i = 0; i < m.tets.size(); ++i) {
    const uint16_t mat = m.materials[i];
    tets[mat]++;
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b)
        REQUIRE((m.vertices[static_cast<std::size_t>(m.tets[i][static_cast<std::size_t>(a)])] -
                 m.vertices[static_cast<std::size_t>(m.tets[i][static_cast<std::size_t>(b)])]).norm() <=
                diag * (1 << want.at(mat).second) * (1 + 1e-12));
  }
  for (const auto& [mat, w] : want) CHECK(tets[mat] == stats_of(r, mat).tets);
  // The uniform 10 mm mesh has coarser GM leaves; 1.3 mm makes more, shorter GM tets.
  CHECK(stats_of(coarse, 2).coarsest_level >= 1);
  CHECK(2 * stats_of(r, 2).tets > 3 * stats_of(coarse, 2).tets);  // 1.7 times here (a thin shell: many voxels at interfaces)
  CHECK(stats_of(r, 2).max_edge < stats_of(coarse, 2).max_edge);
  CHECK(stats_of(r, 2).mean_edge < stats_of(coarse, 2).mean_edge);
  CHECK(r.tets > coarse.tets);
  // The same volumes (each material's voxels) and interfaces as the uniform-size mesh.
  REQUIRE(r.materials.size() == coarse.materials.size());
  for (std::size_t i = 0; i < r.materials.size(); ++i) {
    CHECK(r.materials[i].volume == Approx(r.materials[i].voxel_volume).epsilon(1e-9));
    CHECK(coarse.materials[i].volume == Approx(coarse.materials[i].voxel_volume).epsilon(1e-9));
  }
  check_same_interfaces(interface_coverage(coarse_mesh, l.grid), interface_coverage(m, l.grid));
  const auto q = core::measure_tet_quality(m);
  CHECK(q.inverted == 0);
}

// Nested boxes have flat interfaces that the default octree spans with coarse leaves; sizes refine the
// leaves beside them, so the interface triangles change, but not the interface: the same area on every
// half-voxel square of every interface plane as the mesh without sizes.
TEST_CASE("adaptive sizes: the interfaces of nested boxes stay those of the mesh without sizes", "[dual_contour_adaptive]") {
  const LabelVolume l = nested_boxes(48, {3, 9, 17});
  TetMesh plain_mesh, m;
  const auto plain = adaptive_and_check(l, "no sizes", {}, &plain_mesh);
  const auto r = adaptive_and_check(l, "sizes 1, 8 and default 2", sized({{1, 1.0}, {2, 8.0}}, 2.0), &m);
  CHECK(stats_of(r, 1).level_cap == 0);
  CHECK(stats_of(r, 2).level_cap == 3);
  CHECK(stats_of(r, 3).level_cap == 1);
  CHECK(stats_of(plain, 3).coarsest_level >= 2);
  CHECK(stats_of(r, 3).coarsest_level <= 1);
  CHECK(stats_of(r, 1).max_edge <= std::sqrt(3.0) + 1e-12);
  CHECK(stats_of(r, 3).max_edge <= 2 * std::sqrt(3.0) + 1e-12);
  CHECK(stats_of(r, 1).tets > stats_of(plain, 1).tets);
  for (std::size_t i = 0; i < r.materials.size(); ++i) CHECK(r.materials[i].volume == Approx(r.materials[i].voxel_volume).epsilon(1e-9));
  const auto a = interface_areas(plain_mesh), b = interface_areas(m);
  REQUIRE(a.size() == b.size());
  for (const auto& [k, v] : a) CHECK(b.at(k) == Approx(v).epsilon(1e-9));
  const Coverage ca = interface_coverage(plain_mesh, l.grid), cb = interface_coverage(m, l.grid);
  CHECK(!ca.flat.empty());
  check_same_interfaces(ca, cb);
  // The comparison sees one voxel: moved from material 2 to 3 on the flat 2|3 interface, the interface
  // keeps its area but not its place.
  LabelVolume moved = l;
  moved.at(24, 24, 16) = 3;
  moved.at(24, 24, 30) = 2;
  TetMesh mm;
  adaptive_and_check(moved, "a voxel moved", sized({{1, 1.0}, {2, 8.0}}, 2.0), &mm);
  const Coverage cm = interface_coverage(mm, moved.grid);
  std::size_t differ = 0;
  for (const auto& [k, v] : cb.flat) differ += cm.flat.count(k) == 0 || std::abs(cm.flat.at(k) - v) > 1e-9;
  CHECK(differ > 0);
}

// Random blobs (ambiguous faces and cored cells) with a fine size on one material keep the uniform
// mesh's volumes and interfaces; a size of 2^max_level voxels or more is the mesh without sizes, tet for tet.
TEST_CASE("adaptive sizes: blobs keep their interfaces and a size above the max level changes nothing", "[dual_contour_adaptive]") {
  std::mt19937 rng(11);
  const LabelVolume l = blobs(4, 30, rng, 30.0);  // spacing 0.8 × 1.0 × 1.3
  TetMesh plain_mesh, m, big_mesh;
  const auto plain = adaptive_and_check(l, "blobs, no sizes", {}, &plain_mesh);
  REQUIRE(plain.bridged_faces + plain.cored_cells > 0);
  const auto r = adaptive_and_check(l, "blobs, material 2 at 1.3 mm", sized({{2, 1.3}}), &m);
  CHECK(stats_of(r, 2).coarsest_level == 0);
  CHECK(stats_of(r, 2).tets > stats_of(plain, 2).tets);
  CHECK(r.dc_voxels == plain.dc_voxels);
  CHECK(r.dc_tets == plain.dc_tets);
  check_same_interfaces(interface_coverage(plain_mesh, l.grid), interface_coverage(m, l.grid));
  adaptive_and_check(l, "blobs, default 100 mm", sized({}, 100.0), &big_mesh);
  CHECK(big_mesh.tets == plain_mesh.tets);
  CHECK(big_mesh.vertices == plain_mesh.vertices);
}

TEST_CASE("adaptive sizes: a size below one voxel clamps to one voxel and says so", "[dual_contour_adaptive]") {
  const LabelVolume l = nested_spheres({30, 30, 30}, {1, 1, 1}, {13, 9, 5});
  const auto r = adaptive_and_check(l, "GM 0.4 mm", sized({{2, 0.4}}));
  const auto& t = stats_of(r, 2);
  CHECK(t.clamped);
  CHECK(t.level_cap == 0);
  CHECK(t.leaf_edge == 1.0);
  CHECK(t.coarsest_level == 0);
  CHECK(t.max_edge <= std::sqrt(3.0) + 1e-12);
  CHECK_FALSE(stats_of(r, 1).clamped);
  CHECK(stats_of(r, 1).size_asked == 0);
  CHECK(stats_of(r, 1).level_cap == 5);
}

TEST_CASE("adaptive sizes: sizes that are not positive and finite, and a material given twice, are refused", "[dual_contour_adaptive]") {
  const LabelVolume l = nested_spheres({10, 10, 10}, {1, 1, 1}, {4, 3, 2});
  CHECK_THROWS_WITH(mesh::dual_contour_tet_adaptive(l, sized({{2, -1.0}})), Catch::Contains("material 2") && Catch::Contains("-1"));
  CHECK_THROWS_WITH(mesh::dual_contour_tet_adaptive(l, sized({{3, 0.0}})), Catch::Contains("material 3"));
  CHECK_THROWS_WITH(mesh::dual_contour_tet_adaptive(l, sized({{1, std::nan("")}})), Catch::Contains("nan"));
  CHECK_THROWS_WITH(mesh::dual_contour_tet_adaptive(l, sized({{1, HUGE_VAL}})), Catch::Contains("inf"));
  CHECK_THROWS_WITH(mesh::dual_contour_tet_adaptive(l, sized({}, -2)), Catch::Contains("default size") && Catch::Contains("-2"));
  CHECK_THROWS_WITH(mesh::dual_contour_tet_adaptive(l, sized({{1, 2.0}, {1, 3.0}})), Catch::Contains("two sizes"));
  CHECK_THROWS_AS(mesh::dual_contour_tet_adaptive(l, sized({{1, -2.0}})), Error);
}
