// Dual contouring tet meshes of generated label volumes: the invariants of check_tet_mesh hold on every
// ambiguous 2x2x2 configuration, random multi-material blobs and spheres, and the meshed volume of each
// material is its voxel volume.
#include <hewmesh/error.h>
#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/mesh/dual_contour_tet.h>
#include <hewmesh/core/tet_quality.h>

#include <Eigen/LU>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <zlib.h>

#include "test_support.h"

using namespace hewmesh;

namespace {

LabelVolume make_labels(std::array<int64_t, 3> dims, std::array<double, 3> spacing = {1, 1, 1}) {
  return LabelVolume(Grid::axis_aligned(dims, spacing));
}

// Meshes, checks every invariant and returns the report; `what` names the case in failure messages.
mesh::DualContourTetReport mesh_and_check(const LabelVolume& l, const std::string& what,
                                          const mesh::DualContourTetParams& p = {}, TetMesh* out = nullptr) {
  mesh::DualContourTetReport rep;
  TetMesh m = mesh::dual_contour_tet(l, p, &rep);
  const auto chk = core::check_tet_mesh(m);
  INFO(what);
  INFO(chk.summary());
  if (!chk.examples.empty()) INFO(chk.examples[0].kind << " at " << chk.examples[0].location.transpose() << " " << chk.examples[0].detail);
  REQUIRE(chk.ok());
  if (out) *out = std::move(m);
  return rep;
}

double total_volume(const mesh::DualContourTetReport& r) {
  double v = 0;
  for (const auto& m : r.materials) v += m.volume;
  return v;
}
// With background meshed the materials partition the voxels exactly, except that a cored cell on the
// grid border fills its inner cube (core_radius³ of a cell) with a material also beyond the border.
void check_partition(const mesh::DualContourTetReport& r, double voxels) {
  const double slack = static_cast<double>(r.cored_cells) * std::pow(mesh::DualContourTetParams{}.core_radius, 3);
  REQUIRE(std::abs(total_volume(r) - voxels) <= slack + 1e-9);
}
double total_voxel_volume(const mesh::DualContourTetReport& r) {
  double v = 0;
  for (const auto& m : r.materials) v += m.voxel_volume;
  return v;
}

std::string config_name(const std::array<uint16_t, 8>& c) {
  std::string s;
  for (auto v : c) s += std::to_string(v);
  return s;
}

// Meshes a 2x2x2 volume with the given corner labels (corner b at x = b&1, y = b>>1&1, z = b>>2&1).
void check_cube_config(const std::array<uint16_t, 8>& c, bool background) {
  LabelVolume l = make_labels({2, 2, 2});
  for (int b = 0; b < 8; ++b) l.at(b & 1, (b >> 1) & 1, (b >> 2) & 1) = c[static_cast<std::size_t>(b)];
  bool constant = true;
  for (auto v : c) constant = constant && v == c[0];
  if (constant) return;
  mesh::DualContourTetParams p;
  p.mesh_background = background;
  const auto r = mesh_and_check(l, config_name(c), p);
  // The partition of space is exact: with background meshed, the materials fill the 8 voxels.
  if (background) check_partition(r, 8.0);
}

}  // namespace

TEST_CASE("single voxel is meshed as a closed cube of exactly one voxel volume", "[dual_contour]") {
  LabelVolume l = make_labels({3, 3, 3}, {0.5, 2.0, 1.0});
  l.at(1, 1, 1) = 7;
  TetMesh m;
  const auto r = mesh_and_check(l, "single voxel", {}, &m);
  REQUIRE(r.materials.size() == 1);
  CHECK(r.materials[0].material == 7);
  CHECK(r.materials[0].voxels == 1);
  CHECK(r.materials[0].volume == Approx(1.0).epsilon(1e-12));
  CHECK(r.materials[0].voxel_volume == Approx(1.0));
  // 6 pyramids (one per change edge) of 4 tets.
  CHECK(r.tets == 24);
  CHECK(m.material_list() == std::vector<uint16_t>{7});
}

TEST_CASE("two materials sharing a plane give a conforming interface and exact volumes", "[dual_contour]") {
  LabelVolume l = make_labels({6, 5, 4});
  for (int64_t z = 0; z < 4; ++z)
    for (int64_t y = 0; y < 5; ++y)
      for (int64_t x = 0; x < 6; ++x) l.at(x, y, z) = x < 3 ? 1 : 2;
  const auto r = mesh_and_check(l, "two halves");
  REQUIRE(r.materials.size() == 2);
  for (const auto& m : r.materials) CHECK(m.volume == Approx(m.voxel_volume).epsilon(1e-12));
  CHECK(r.bridged_faces == 0);
  CHECK(r.cored_cells == 0);
}

TEST_CASE("every binary 2x2x2 configuration meshes to a valid mesh, with and without background", "[dual_contour]") {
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
}

TEST_CASE("every three-label 2x2x2 configuration meshes to a valid mesh", "[dual_contour]") {
  std::array<uint16_t, 8> c{};
  for (int code = 0; code < 6561; ++code) {
    int k = code;
    for (int b = 0; b < 8; ++b) c[static_cast<std::size_t>(b)] = static_cast<uint16_t>(k % 3), k /= 3;
    check_cube_config(c, code % 2 == 0);
  }
}

TEST_CASE("sampled four- and five-label 2x2x2 configurations mesh to valid meshes", "[dual_contour]") {
  std::mt19937 rng(5);
  std::array<uint16_t, 8> c{};
  for (int i = 0; i < 3000; ++i) {
    const int labels = 4 + i % 2;
    for (auto& v : c) v = static_cast<uint16_t>(rng() % static_cast<unsigned>(labels));
    check_cube_config(c, i % 3 == 0);
  }
}

TEST_CASE("random 3x3x3 label configurations with 2-4 labels mesh to valid meshes", "[dual_contour]") {
  // Neighbouring ambiguous faces and cored cells interact here.
  std::mt19937 rng(11);
  for (int i = 0; i < 1500; ++i) {
    LabelVolume l = make_labels({3, 3, 3});
    const unsigned labels = 2 + static_cast<unsigned>(i % 3);
    for (auto& v : l.data) v = static_cast<uint16_t>(rng() % labels);
    bool constant = std::all_of(l.data.begin(), l.data.end(), [&](uint16_t v) { return v == l.data[0]; });
    if (constant) continue;
    mesh::DualContourTetParams p;
    p.mesh_background = i % 2 == 0;
    const auto r = mesh_and_check(l, "3x3x3 case " + std::to_string(i), p);
    if (p.mesh_background) check_partition(r, 27.0);
  }
}

TEST_CASE("random label blobs with 2 to 6 materials keep every material's volume within 1%", "[dual_contour]") {
  std::mt19937 rng(3);
  for (int materials = 2; materials <= 6; ++materials) {
    // Smooth random field: sum of a few Gaussian bumps per material, label = argmax (0 where all small).
    const int64_t n = 20;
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
            f[static_cast<std::size_t>(b[3])] += std::exp(-d2 / 18.0);
          }
          const auto best = std::max_element(f.begin(), f.end()) - f.begin();
          l.at(x, y, z) = f[static_cast<std::size_t>(best)] < 0.3 ? 0 : static_cast<uint16_t>(best + 1);
        }
    for (bool bg : {false, true}) {
      mesh::DualContourTetParams p;
      p.mesh_background = bg;
      const auto r = mesh_and_check(l, std::to_string(materials) + " blob materials", p);
      for (const auto& m : r.materials) {
        INFO("material " << m.material << " voxels " << m.voxels);
        CHECK(std::abs(m.volume - m.voxel_volume) <= 0.01 * m.voxel_volume);
      }
      if (bg) check_partition(r, total_voxel_volume(r));
    }
  }
}

TEST_CASE("salt-and-pepper labels (ambiguities everywhere) still give a valid mesh", "[dual_contour]") {
  std::mt19937 rng(17);
  LabelVolume l = make_labels({14, 13, 12});
  for (auto& v : l.data) v = static_cast<uint16_t>(rng() % 4);
  mesh::DualContourTetParams p;
  p.mesh_background = true;
  const auto r = mesh_and_check(l, "salt and pepper", p);
  CHECK(r.cored_cells > 100);
  CHECK(r.bridged_faces > 100);
  check_partition(r, 14.0 * 13 * 12);
}

TEST_CASE("nested spheres in an oblique, mirrored frame keep volumes and orientation", "[dual_contour]") {
  const int64_t n = 24;
  LabelVolume l = make_labels({n, n, n});
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() << -0.9, 0.1, 0, 0.05, 1.1, 0, 0, 0.2, 0.7;  // det < 0
  T.col(3).head<3>() << 10, -4, 3;
  l.grid.voxel_to_world = T;
  for (int64_t z = 0; z < n; ++z)
    for (int64_t y = 0; y < n; ++y)
      for (int64_t x = 0; x < n; ++x) {
        const double r = std::sqrt((x - 11.3) * (x - 11.3) + (y - 12.1) * (y - 12.1) + (z - 11.7) * (z - 11.7));
        l.at(x, y, z) = r < 5 ? 3 : r < 8 ? 2 : r < 10.5 ? 1 : 0;
      }
  const auto r = mesh_and_check(l, "nested spheres");
  const double vv = std::abs(T.topLeftCorner<3, 3>().determinant());
  REQUIRE(r.materials.size() == 3);
  for (const auto& m : r.materials) {
    CHECK(m.voxel_volume == Approx(static_cast<double>(m.voxels) * vv));
    CHECK(std::abs(m.volume - m.voxel_volume) <= 0.01 * m.voxel_volume);
  }
}

TEST_CASE("mass-centre dual vertices keep every invariant and spheres within 2% of their voxel volume", "[dual_contour]") {
  const int64_t n = 26;
  LabelVolume l = make_labels({n, n, n});
  for (int64_t z = 0; z < n; ++z)
    for (int64_t y = 0; y < n; ++y)
      for (int64_t x = 0; x < n; ++x) {
        const double r = std::sqrt((x - 12.5) * (x - 12.5) + (y - 12.2) * (y - 12.2) + (z - 12.9) * (z - 12.9));
        l.at(x, y, z) = r < 6 ? 2 : r < 11 ? 1 : 0;
      }
  mesh::DualContourTetParams p;
  p.mass_centre_weight = 1.0;
  TetMesh m;
  const auto r = mesh_and_check(l, "mass centres", p, &m);
  CHECK(r.relaxed_cells > 0);
  for (const auto& mm : r.materials) CHECK(std::abs(mm.volume - mm.voxel_volume) <= 0.02 * mm.voxel_volume);
  const auto q = core::measure_tet_quality(m);
  CHECK(q.inverted == 0);
}

TEST_CASE("uniform interior is tiled by BCC tets with 60 and 90 degree dihedral angles", "[dual_contour]") {
  LabelVolume l = make_labels({5, 5, 5});
  for (auto& v : l.data) v = 1;
  l.at(0, 0, 0) = 2;
  TetMesh m;
  mesh_and_check(l, "nearly uniform", {}, &m);
  const auto q = core::measure_tet_quality(m);
  CHECK(q.inverted == 0);
  CHECK(q.dihedral_max == Approx(90).margin(1e-9));
  CHECK(q.dihedral_min >= 45.0 - 1e-9);
}

TEST_CASE("constant or all-background label volumes are refused with a clear error", "[dual_contour]") {
  LabelVolume bg = make_labels({4, 4, 4});
  CHECK_THROWS_WITH(mesh::dual_contour_tet(bg), Catch::Contains("background"));
  LabelVolume one = make_labels({4, 4, 4});
  for (auto& v : one.data) v = 5;
  try {
    mesh::dual_contour_tet(one);
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::InvalidInput);
    CHECK(std::string(e.what()).find("label 5") != std::string::npos);
  }
  LabelVolume empty;
  CHECK_THROWS_AS(mesh::dual_contour_tet(empty), Error);
}

namespace {
// BrainWeb crisp phantom (181x217x181 uint8, gzip) merged to CSF=1, GM=2 (grey + glial), WM=3, others 0.
// Read with zlib directly so this test does not depend on the volume readers.
bool read_brainweb_merged(const std::filesystem::path& file, LabelVolume& out) {
  gzFile f = gzopen(file.c_str(), "rb");
  if (!f) return false;
  out = LabelVolume(Grid::axis_aligned({181, 217, 181}, {1, 1, 1}));
  std::vector<uint8_t> raw(out.data.size());
  const int n = gzread(f, raw.data(), static_cast<unsigned>(raw.size()));
  gzclose(f);
  if (n != static_cast<int>(raw.size())) return false;
  static constexpr std::array<uint16_t, 10> merge{0, 1, 2, 3, 0, 0, 0, 0, 2, 0};
  for (std::size_t i = 0; i < raw.size(); ++i) out.data[i] = raw[i] < 10 ? merge[raw[i]] : 0;
  return true;
}
}  // namespace

TEST_CASE("BrainWeb phantom CSF/GM/WM mesh keeps every invariant and each volume within 1%", "[dual_contour][data]") {
  const auto file = test::shared_data_file("brainweb/phantom_1.0mm_normal_crisp.rawb.gz");
  LabelVolume l;
  REQUIRE(read_brainweb_merged(file, l));
  TetMesh m;
  const auto r = mesh_and_check(l, "brainweb", {}, &m);
  REQUIRE(r.materials.size() == 3);
  for (const auto& mm : r.materials) {
    INFO("material " << mm.material << " volume " << mm.volume << " voxel volume " << mm.voxel_volume);
    CHECK(std::abs(mm.volume - mm.voxel_volume) <= 0.01 * mm.voxel_volume);
  }
  const auto q = core::measure_tet_quality(m);
  CHECK(q.inverted == 0);
  WARN("brainweb: " << r.tets << " tets, " << r.vertices << " vertices, " << r.bridged_faces << " bridged faces, "
                    << r.cored_cells << " cored cells, " << r.seconds << " s; dihedral " << q.dihedral_min << ".."
                    << q.dihedral_max << ", Joe-Liu min " << q.joe_liu_min);
}
