#include "hex_shapes.h"

#include <hewmesh/core/check_hex_mesh.h>
#include <hewmesh/mesh/downsample_labels.h>
#include <hewmesh/mesh/dual_contour_hex.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/mesh/pillow_hex.h>
#include <hewmesh/core/hex_quality.h>
#include <hewmesh/quality/optimize_hex.h>

#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <random>

using namespace hewmesh;

namespace {

// A block of n³ unit cubes of material 1.
HexMesh block(int n) {
  LabelVolume v = test::label_grid(n, n, n);
  for (auto& l : v.data) l = 1;
  v.data[0] = 2;  // two labels so that it can be meshed; the corner cube is material 2
  mesh::DualContourHexParams p;
  p.mass_centre_weight = 0;
  return mesh::dual_contour_hex(v, p);
}

}  // namespace

TEST_CASE("optimisation raises the minimum scaled Jacobian of a jittered block and keeps its faces flat", "[optimize_hex]") {
  HexMesh m = block(5);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> d(-0.3, 0.3);
  std::vector<Eigen::Vector3d> start = m.vertices;
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    for (int a = 0; a < 3; ++a) {
      const double c = m.vertices[v][a];
      if (c > -0.4 && c < 4.4) m.vertices[v][a] += d(rng);  // stays on the box faces
    }
  const auto before = core::measure_hex_quality(m);
  quality::OptimizeHexReport r;
  quality::optimize_hex(m, {}, &r);
  const auto after = core::measure_hex_quality(m);
  CHECK(r.moves > 0);
  CHECK(r.scaled_jacobian_min_before == Approx(before.scaled_jacobian_min));
  CHECK(after.scaled_jacobian_min > before.scaled_jacobian_min + 0.1);
  CHECK(after.inverted == 0);
  CHECK(core::check_hex_mesh(m).ok());
  // Vertices on one face of the box move within it; edge and corner vertices do not move.
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    for (int a = 0; a < 3; ++a)
      if (std::abs(start[v][a] + 0.5) < 1e-9 || std::abs(start[v][a] - 4.5) < 1e-9)
        CHECK(m.vertices[v][a] == Approx(start[v][a]));
}

TEST_CASE("optimisation untangles an interior vertex pushed through a face", "[optimize_hex]") {
  HexMesh m = block(3);
  // An interior vertex (shared by eight cubes of material 1) pushed through the far face of its cubes.
  std::size_t centre = 0;
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if ((m.vertices[v] - Eigen::Vector3d(1.5, 1.5, 1.5)).norm() < 1e-9) centre = v;
  m.vertices[centre] = Eigen::Vector3d(2.7, 1.5, 1.5);
  REQUIRE(core::measure_hex_quality(m).inverted > 0);
  quality::OptimizeHexParams p;
  p.target = 0.95;  // climb on towards the cube once untangled
  quality::optimize_hex(m, p);
  const auto q = core::measure_hex_quality(m);
  CHECK(q.inverted == 0);
  CHECK(q.scaled_jacobian_min > 0.9);
}

TEST_CASE("pillowed, smoothed and optimised nested balls have no inverted hex, min scaled Jacobian >= 0.3, "
          "condition number <= 10 and volumes within 2%", "[optimize_hex]") {
  mesh::MeshHexReport r;
  const HexMesh m = mesh::mesh_hex(test::nested_balls(26, 11.5, 7.0), {}, &r);
  const auto& q = r.quality;
  INFO("min SJ " << q.scaled_jacobian_min << " max cond " << q.condition_max << " moves " << r.optimization.moves);
  CHECK(r.pillowing.doublets_before > 0);
  CHECK(r.pillowing.doublets_after == 0);
  CHECK(r.move.reached > r.move.targets / 2);
  CHECK(q.inverted == 0);
  CHECK(q.scaled_jacobian_min >= 0.3);
  CHECK(q.condition_max <= 10);
  CHECK(core::check_hex_mesh(m).ok());
  REQUIRE(q.materials.size() == r.contour.materials.size());
  for (std::size_t i = 0; i < q.materials.size(); ++i) {
    INFO("material " << i << " " << q.materials[i].volume << " voxels " << r.contour.materials[i].voxel_volume);
    CHECK(std::abs(q.materials[i].volume - r.contour.materials[i].voxel_volume) <= 0.02 * r.contour.materials[i].voxel_volume);
  }
}

TEST_CASE("the hex pipeline on noisy label blobs stays valid: no inverted hex and a conforming manifold mesh",
          "[optimize_hex]") {
  mesh::MeshHexReport r;
  const HexMesh m = mesh::mesh_hex(test::random_blobs(16, 3, 11), {}, &r);
  INFO("min SJ " << r.quality.scaled_jacobian_min << " repaired " << r.contour.repaired_voxels);
  CHECK(r.quality.inverted == 0);
  CHECK(r.quality.scaled_jacobian_min > 0);
  CHECK(r.optimization.scaled_jacobian_min_after >= r.optimization.scaled_jacobian_min_before);
  CHECK(core::check_hex_mesh(m).ok());
}

TEST_CASE("hex meshes of labels coarsened by 2 and 3 keep the fine labels' volumes within 2%", "[optimize_hex]") {
  // A core (3) in a thin shell (2, 3.5 voxels) in a ball (1), like a cortex meshed at 2–3 mm. (A shell
  // thinner than a coarse voxel can keep more than its volume: repair closes its holes, and no voxel of
  // the closed one-voxel sheet can give volume back without opening a non-manifold spot.)
  const int64_t n = 60;
  LabelVolume fine(Grid::axis_aligned({n, n, n}, {1, 1, 1}));
  std::array<double, 4> source{};
  for (int64_t z = 0; z < n; ++z)
    for (int64_t y = 0; y < n; ++y)
      for (int64_t x = 0; x < n; ++x) {
        const double c = 29.5, r = std::sqrt((x - c) * (x - c) + (y - c) * (y - c) + 0.7 * (z - c) * (z - c));
        const uint16_t l = r < 17 ? 3 : r < 20.5 ? 2 : r < 26 ? 1 : 0;
        fine.at(x, y, z) = l;
        source[l] += 1;
      }
  for (int step : {2, 3}) {
    for (bool keep : {true, false}) {
      mesh::MeshHexReport r;
      const HexMesh m = mesh::mesh_hex(mesh::downsample_labels(fine, step, keep), {}, &r);
      double worst = 0;
      for (const auto& mv : r.quality.materials)
        worst = std::max(worst, std::abs(mv.volume - source[mv.material]) / source[mv.material]);
      INFO("step " << step << (keep ? " keeping volumes" : " majority only") << ": worst volume error " << 100 * worst
           << "%, repaired " << r.contour.repaired_voxels << ", rebalanced " << r.contour.rebalanced_voxels);
      if (keep) {
        CHECK(worst <= 0.02);
        CHECK(r.quality.inverted == 0);
        CHECK(r.quality.scaled_jacobian_min >= 0.3);
        CHECK(core::check_hex_mesh(m).ok());
      } else {
        CHECK(worst > 0.02);  // what the re-vote fixes
      }
    }
  }
}

TEST_CASE("optimisation and the move in parallel conflict-free batches give exactly the serial loop's mesh", "[optimize_hex][threads]") {
  // A 24³ block jittered everywhere inside (many neighbouring bad hexes, so batches are deep and wide).
  HexMesh m = block(24);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> d(-0.35, 0.35);
  for (auto& x : m.vertices)
    for (int a = 0; a < 3; ++a)
      if (x[a] > 0.5 && x[a] < 22.5) x[a] += d(rng);
  const HexMesh jittered = m;
  quality::OptimizeHexParams p;
  p.target = 0.6;
  HexMesh serial = jittered, parallel = jittered;
  quality::OptimizeHexReport rs, rp;
  p.parallel = false;
  quality::optimize_hex(serial, p, &rs);
  p.parallel = true;
  quality::optimize_hex(parallel, p, &rp);
  REQUIRE(rs.moves > 1000);
  CHECK(serial.vertices == parallel.vertices);
  CHECK(rs.moves == rp.moves);
  CHECK(rs.attempts == rp.attempts);
  CHECK(rs.skipped == rp.skipped);
  CHECK(rs.passes == rp.passes);
  CHECK(rs.scaled_jacobian_min_after > rs.scaled_jacobian_min_before);

  // The move: every vertex towards a random target, as far as the quality floor allows.
  std::vector<Eigen::Vector3d> targets = serial.vertices;
  for (auto& x : targets)
    for (int a = 0; a < 3; ++a) x[a] += 2 * d(rng);
  quality::MoveTowardsParams mp;
  mp.max_volume_change = 0;
  HexMesh ms = serial, mpar = serial;
  quality::MoveTowardsReport as, ap;
  mp.parallel = false;
  quality::move_towards(ms, targets, mp, &as);
  mp.parallel = true;
  quality::move_towards(mpar, targets, mp, &ap);
  REQUIRE(as.reached + as.partly > 1000);
  REQUIRE(as.targets - as.reached > 100);  // some stay short: the floor binds
  CHECK(ms.vertices == mpar.vertices);
  CHECK(as.reached == ap.reached);
  CHECK(as.partly == ap.partly);
}
