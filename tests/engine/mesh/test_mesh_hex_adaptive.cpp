#include "hex_shapes.h"

#include <hewmesh/error.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/core/check_hex_mesh.h>
#include <hewmesh/mesh/downsample_labels.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/mesh/mesh_hex_adaptive.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <test_support.h>

using namespace hewmesh;
using test::require_valid;

namespace {

// Each material's mesh volume within `tol` of its input voxel volume.
void require_volumes(const mesh::MeshHexAdaptiveReport& r, double tol) {
  REQUIRE(r.quality.materials.size() == r.contour.materials.size());
  for (std::size_t i = 0; i < r.contour.materials.size(); ++i) {
    const auto& s = r.contour.materials[i];
    INFO("material " << s.material << " voxel volume " << s.voxel_volume << " mesh " << r.quality.materials[i].volume);
    CHECK(r.quality.materials[i].material == s.material);
    CHECK(std::abs(r.quality.materials[i].volume - s.voxel_volume) <= tol * s.voxel_volume);
  }
}

LabelVolume ball(int64_t n, double radius) {
  LabelVolume v = test::label_grid(n, n, n);
  const double c = 0.5 * static_cast<double>(n - 1);
  for (int64_t z = 0; z < n; ++z)
    for (int64_t y = 0; y < n; ++y)
      for (int64_t x = 0; x < n; ++x)
        v.at(x, y, z) = std::sqrt((x - c) * (x - c) + (y - c) * (y - c) + (z - c) * (z - c)) < radius ? 1 : 0;
  return v;
}

}  // namespace

TEST_CASE("adaptive refinement without pillowing: conforming, voxel volumes, voxel cubes only near the interface", "[mesh_hex_adaptive]") {
  const LabelVolume v = ball(40, 16);
  mesh::MeshHexAdaptiveParams p;
  p.hex.pillow = false;
  p.hex.mass_centre_weight = 0;
  mesh::MeshHexAdaptiveReport r;
  const HexMesh m = mesh::mesh_hex_adaptive(v, p, &r);
  require_valid(m);
  // Only interior vertices and interface vertices in their tangent plane move, so volumes stay close.
  require_volumes(r, 0.005);
  REQUIRE(r.refined_cubes.size() == 2);
  CHECK(r.refined_cubes[0] > 0);
  CHECK(r.refined_cubes[1] > 0);
  CHECK(r.cube_size == std::vector<int64_t>{9, 3});
  // Coarser inside: fewer hexes than voxels of the ball, and not all of them voxel cubes.
  CHECK(r.hexes_before_pillow < r.contour.materials[0].voxels);
  CHECK(r.voxel_hexes < r.hexes_before_pillow);
  CHECK(r.quality.inverted == 0);
}

TEST_CASE("adaptive hex mesh of a sphere passes the checker with volumes within 2% and fewer hexes than uniform", "[mesh_hex_adaptive]") {
  const LabelVolume v = ball(48, 20);
  mesh::MeshHexAdaptiveReport r;
  const HexMesh m = mesh::mesh_hex_adaptive(v, {}, &r);
  require_valid(m);
  require_volumes(r, 0.02);
  mesh::MeshHexReport u;
  mesh::mesh_hex(v, {}, &u);
  WARN("sphere r=20: adaptive " << r.quality.elements << " hexes (" << r.hexes_before_pillow << " before pillowing, "
       << r.voxel_hexes << " voxel cubes), uniform " << u.quality.elements << "; SJ min " << r.quality.scaled_jacobian_min
       << " (uniform " << u.quality.scaled_jacobian_min << "), condition max " << r.quality.condition_max);
  CHECK(r.quality.elements < u.quality.elements);
  CHECK(r.pillowing.pillowed_faces > 0);
  CHECK(r.quality.scaled_jacobian_min >= 0.3);
  CHECK(r.quality.condition_max < 10);
}

TEST_CASE("adaptive hex mesh of two nested shells passes the checker with volumes within 2%", "[mesh_hex_adaptive]") {
  const LabelVolume v = test::nested_balls(44, 19, 12);
  mesh::MeshHexAdaptiveReport r;
  const HexMesh m = mesh::mesh_hex_adaptive(v, {}, &r);
  require_valid(m);
  require_volumes(r, 0.02);
  CHECK(r.quality.materials.size() == 2);
  CHECK(r.quality.scaled_jacobian_min > 0.2);
}

TEST_CASE("adaptive hex meshes of random label blobs pass the checker with volumes within 2%", "[mesh_hex_adaptive]") {
  for (unsigned seed : {1u, 2u}) {
    INFO("seed " << seed);
    // Blobs in the middle of a larger background box, so that some of it is coarse.
    const LabelVolume b = test::random_blobs(16, 3, seed);
    LabelVolume v = test::label_grid(34, 34, 34);
    for (int64_t z = 0; z < 16; ++z)
      for (int64_t y = 0; y < 16; ++y)
        for (int64_t x = 0; x < 16; ++x) v.at(x + 9, y + 9, z + 9) = b.at(x, y, z);
    for (int levels : {1, 2}) {
      INFO("levels " << levels);
      mesh::MeshHexAdaptiveParams p;
      p.levels = levels;
      mesh::MeshHexAdaptiveReport r;
      const HexMesh m = mesh::mesh_hex_adaptive(v, p, &r);
      require_valid(m);
      require_volumes(r, 0.02);
      CHECK(r.quality.inverted == 0);
    }
  }
}

TEST_CASE("levels 0 is the voxel mesh and bad parameters are refused", "[mesh_hex_adaptive]") {
  const LabelVolume v = ball(12, 4);
  mesh::MeshHexAdaptiveParams p;
  p.levels = 0;
  p.hex.pillow = false;
  p.hex.optimize = false;
  p.hex.mass_centre_weight = 0;
  mesh::MeshHexAdaptiveReport r;
  const HexMesh m = mesh::mesh_hex_adaptive(v, p, &r);
  require_valid(m);
  CHECK(r.voxel_hexes == r.contour.materials[0].voxels);
  CHECK(static_cast<int64_t>(m.hexes.size()) == r.contour.materials[0].voxels);
  p.levels = 5;
  CHECK_THROWS_AS(mesh::mesh_hex_adaptive(v, p), Error);
  p.levels = 2;
  p.transition = {0.2, 0.3, 0.1};
  CHECK_THROWS_AS(mesh::mesh_hex_adaptive(v, p), Error);
}

TEST_CASE("adaptive hex mesh of the BrainWeb phantom (CSF/GM/WM) at step 3 passes the checker with volumes within 2%", "[mesh_hex_adaptive][data]") {
  const auto file = test::shared_data_file("brainweb/phantom_1.0mm_normal_crisp.rawb.gz");
  if (file.empty()) HEWMESH_SKIP("../shared/data/brainweb/phantom_1.0mm_normal_crisp.rawb.gz not found");
  io::ReadOptions ro;
  ro.raw.dims = std::array<int64_t, 3>{181, 217, 181};
  LabelVolume l = io::read_labels(file, ro);
  for (auto& x : l.data) x = x == 1 ? 1 : (x == 2 || x == 8) ? 2 : x == 3 ? 3 : 0;
  const LabelVolume d = mesh::downsample_labels(l, 3);
  mesh::MeshHexAdaptiveReport r;
  const HexMesh m = mesh::mesh_hex_adaptive(d, {}, &r);
  require_valid(m);
  require_volumes(r, 0.02);
  CHECK(r.quality.inverted == 0);
  WARN("phantom step 3 adaptive: " << r.quality.elements << " hexes, SJ min " << r.quality.scaled_jacobian_min
                                   << ", condition max " << r.quality.condition_max << ", " << r.seconds << " s");
}

// Measurement, hidden from ctest: `test_engine "[hexadapt_ratio]"` prints hexes, quality and seconds of
// the adaptive and uniform meshes of nested balls in a 96³ grid (outer radius 40, inner 25).
TEST_CASE("adaptive vs uniform hex counts on large nested balls", "[.][hexadapt_ratio]") {
  const LabelVolume v = test::nested_balls(96, 40, 25);
  mesh::MeshHexAdaptiveReport r;
  const HexMesh m = mesh::mesh_hex_adaptive(v, {}, &r);
  require_valid(m);
  require_volumes(r, 0.02);
  mesh::MeshHexReport u;
  mesh::mesh_hex(v, {}, &u);
  WARN("nested balls 96^3: adaptive " << r.quality.elements << " hexes (SJ min " << r.quality.scaled_jacobian_min
       << ", condition max " << r.quality.condition_max << ", " << r.seconds << " s), uniform " << u.quality.elements
       << " (SJ min " << u.quality.scaled_jacobian_min << ", condition max " << u.quality.condition_max << ", "
       << u.seconds << " s), ratio " << static_cast<double>(u.quality.elements) / static_cast<double>(r.quality.elements));
  CHECK(r.quality.elements < u.quality.elements);
}
