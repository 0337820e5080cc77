#include "hex_shapes.h"

#include <hewmesh/error.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/core/check_hex_mesh.h>
#include <hewmesh/mesh/dual_contour_hex.h>
#include <hewmesh/core/hex_quality.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <test_support.h>

using namespace hewmesh;
using test::require_valid;

namespace {

int64_t count_label(const LabelVolume& v, uint16_t l) {
  int64_t n = 0;
  for (uint16_t x : v.data) n += x == l;
  return n;
}

}  // namespace

TEST_CASE("with centred dual vertices every meshed voxel is one cube and volumes are exact", "[dual_contour_hex]") {
  const LabelVolume v = test::nested_balls(14, 6.0, 3.0);
  mesh::DualContourHexParams p;
  p.mass_centre_weight = 0;
  mesh::DualContourHexReport r;
  const HexMesh m = mesh::dual_contour_hex(v, p, &r);
  require_valid(m);
  CHECK(r.hexes == count_label(v, 1) + count_label(v, 2));
  const auto q = core::measure_hex_quality(m);
  CHECK(q.scaled_jacobian_min == Approx(1.0));
  CHECK(q.condition_max == Approx(1.0));
  REQUIRE(r.materials.size() == 2);
  for (const auto& s : r.materials) CHECK(s.volume == Approx(s.voxel_volume));
}

TEST_CASE("mass-centre dual vertices keep nested-ball volumes within 2% and hexes positive", "[dual_contour_hex]") {
  const LabelVolume v = test::nested_balls(24, 10.5, 5.5);
  mesh::DualContourHexReport r;
  const HexMesh m = mesh::dual_contour_hex(v, {}, &r);
  require_valid(m);
  CHECK(r.moved_vertices > 0);
  REQUIRE(r.materials.size() == 2);
  for (const auto& s : r.materials) {
    INFO("material " << s.material << " mesh " << s.volume << " voxels " << s.voxel_volume);
    CHECK(std::abs(s.volume - s.voxel_volume) <= 0.02 * s.voxel_volume);
  }
  CHECK(core::measure_hex_quality(m).inverted == 0);
}

TEST_CASE("random label blobs are relabelled until every material boundary is a closed manifold", "[dual_contour_hex]") {
  for (unsigned seed : {1u, 2u, 3u}) {
    const LabelVolume v = test::random_blobs(16, 4, seed);
    mesh::DualContourHexReport r;
    const HexMesh m = mesh::dual_contour_hex(v, {}, &r);
    INFO("seed " << seed << " repaired " << r.repaired_voxels);
    CHECK(r.repaired_voxels > 0);
    CHECK(r.repaired_voxels < static_cast<int64_t>(v.data.size()) / 10);  // noise: many twisted spots
    require_valid(m);
  }
}

TEST_CASE("repair gives volume back: each material keeps its input voxel count on random label blobs", "[dual_contour_hex]") {
  for (unsigned seed : {1u, 2u, 3u}) {
    const LabelVolume v = test::random_blobs(20, 4, seed);
    mesh::DualContourHexParams p;
    p.mass_centre_weight = 0;  // voxel cubes: the mesh volume is the relabelled voxel count
    mesh::DualContourHexReport kept, moved;
    const HexMesh m = mesh::dual_contour_hex(v, p, &kept);
    p.keep_volumes = false;
    mesh::dual_contour_hex(v, p, &moved);
    require_valid(m);
    INFO("seed " << seed << " repaired " << kept.repaired_voxels << " rebalanced " << kept.rebalanced_voxels);
    CHECK(kept.rebalanced_voxels > 0);
    double error_kept = 0, error_moved = 0;
    for (std::size_t i = 0; i < kept.materials.size(); ++i) {
      const auto &a = kept.materials[i], &b = moved.materials[i];
      INFO("material " << a.material << ": voxels " << a.voxels << ", kept " << a.volume << ", without " << b.volume);
      CHECK(std::abs(a.volume - a.voxel_volume) <= 0.005 * a.voxel_volume);
      error_kept += std::abs(a.volume - a.voxel_volume);
      error_moved += std::abs(b.volume - b.voxel_volume);
    }
    CHECK(error_kept < error_moved);
  }
}

TEST_CASE("voxels touching only along an edge are an error naming the voxel when repair is off", "[dual_contour_hex]") {
  LabelVolume v = test::label_grid(5, 5, 4);
  v.at(1, 1, 1) = 1;
  v.at(2, 2, 1) = 1;
  mesh::DualContourHexParams p;
  p.repair = false;
  try {
    mesh::dual_contour_hex(v, p);
    FAIL("expected an error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::InvalidInput);
    CHECK_THAT(e.what(), Catch::Contains("voxel (1, 1, 1)") && Catch::Contains("material 1"));
  }
  mesh::DualContourHexReport r;
  require_valid(mesh::dual_contour_hex(v, {}, &r));  // repair joins them
  CHECK(r.repaired_voxels == 1);
}

TEST_CASE("hexes stay positively oriented on a left-handed voxel grid in world millimetres", "[dual_contour_hex]") {
  LabelVolume v = test::nested_balls(12, 5.0, 2.5);
  v.grid.voxel_to_world(0, 0) = -0.8;  // x flipped, anisotropic
  v.grid.voxel_to_world(2, 2) = 1.5;
  v.grid.voxel_to_world(0, 3) = 40;
  mesh::DualContourHexParams p;
  p.mass_centre_weight = 0;
  mesh::DualContourHexReport r;
  const HexMesh m = mesh::dual_contour_hex(v, p, &r);
  require_valid(m);
  for (const auto& s : r.materials) CHECK(s.volume == Approx(s.voxel_volume));
  CHECK(r.materials[0].voxel_volume == Approx(count_label(v, 1) * 0.8 * 1.5));
}

TEST_CASE("a constant label volume is refused with a clear message", "[dual_contour_hex]") {
  LabelVolume v = test::label_grid(3, 3, 3);
  CHECK_THROWS_WITH(mesh::dual_contour_hex(v), Catch::Contains("background"));
  for (auto& l : v.data) l = 4;
  CHECK_THROWS_WITH(mesh::dual_contour_hex(v), Catch::Contains("label 4"));
}

TEST_CASE("the BrainWeb phantom's nine tissues are repaired to manifold material boundaries (274 sweeps, over the old limit of 200)", "[dual_contour_hex][data]") {
  const auto file = test::shared_data_file("brainweb/phantom_1.0mm_normal_crisp.rawb.gz");
  if (file.empty()) HEWMESH_SKIP("../shared/data/brainweb/phantom_1.0mm_normal_crisp.rawb.gz not found");
  io::ReadOptions ro;
  ro.raw.dims = std::array<int64_t, 3>{181, 217, 181};
  const LabelVolume l = io::read_labels(file, ro);  // 0 background, 1..9 tissues (skin, skull, fat: thin layers)
  mesh::DualContourHexParams p;
  mesh::DualContourHexReport r;
  const LabelVolume fixed = mesh::repair_hex_labels(l, p, &r);
  CHECK(r.materials.size() == 9);
  CHECK(r.repaired_voxels > 0);
  // What repair gives is clean: with repair off nothing is left to report.
  mesh::DualContourHexParams off;
  off.repair = false;
  CHECK_NOTHROW(mesh::repair_hex_labels(fixed, off));
  // The sweep limit is what refused these labels before (the error names a voxel).
  p.max_repair_sweeps = 200;
  CHECK_THROWS_WITH(mesh::repair_hex_labels(l, p), Catch::Contains("not a manifold at voxel"));
}
