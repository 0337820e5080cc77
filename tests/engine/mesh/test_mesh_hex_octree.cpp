#include "hex_shapes.h"

#include <hewmesh/error.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/core/check_hex_mesh.h>
#include <hewmesh/mesh/downsample_labels.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/mesh/mesh_hex_adaptive.h>
#include <hewmesh/mesh/mesh_hex_octree.h>
#include <hewmesh/core/hex_quality.h>

#include <catch2/catch.hpp>
#include <tbb/global_control.h>
#include <algorithm>
#include <cmath>
#include <map>
#include <test_support.h>

using namespace hewmesh;
using test::require_valid;

namespace {

// Each material's mesh volume within `tol` of its input voxel volume.
void require_volumes(const mesh::MeshHexOctreeReport& r, double tol) {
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

// The edge length of a hex that is an axis-aligned cube (its eight corners at its bounding box's
// corners, all sides equal), or 0.
double cube_side(const HexMesh& m, std::size_t h) {
  Eigen::Vector3d lo = m.vertices[static_cast<std::size_t>(m.hexes[h][0])], hi = lo;
  for (int32_t v : m.hexes[h]) lo = lo.cwiseMin(m.vertices[static_cast<std::size_t>(v)]), hi = hi.cwiseMax(m.vertices[static_cast<std::size_t>(v)]);
  const Eigen::Vector3d d = hi - lo;
  if (std::abs(d[0] - d[1]) > 1e-9 || std::abs(d[0] - d[2]) > 1e-9) return 0;
  for (int32_t v : m.hexes[h])
    for (int a = 0; a < 3; ++a) {
      const double p = m.vertices[static_cast<std::size_t>(v)][a];
      if (std::abs(p - lo[a]) > 1e-9 && std::abs(p - hi[a]) > 1e-9) return 0;
    }
  return d[0];
}

}  // namespace

TEST_CASE("octree hex refinement is 2:1 graded: exact cubes of 1, 2 and 4 voxels, and cubes meeting at a vertex differ by at most one level", "[mesh_hex_octree]") {
  const LabelVolume v = ball(56, 24);
  mesh::MeshHexOctreeParams p;
  p.levels = 2;
  p.hex.pillow = false;
  p.hex.mass_centre_weight = 0;
  p.hex.optimize = false;
  p.untangle = false;  // the first positions, so that the exact cubes are still exact
  mesh::MeshHexOctreeReport r;
  const HexMesh m = mesh::mesh_hex_octree(v, p, &r);
  require_valid(m);
  require_volumes(r, 1e-9);
  REQUIRE(r.level_hexes.size() == 3);
  CHECK(r.cube_size == std::vector<int64_t>{4, 2});
  WARN("ball r=24, levels 2: exact cubes of 1, 2, 4 voxels: " << r.level_hexes[0] << ", " << r.level_hexes[1] << ", "
       << r.level_hexes[2] << "; transition hexes " << r.transition_hexes << "; closure cubes " << r.closure_cubes);
  for (int64_t n : r.level_hexes) CHECK(n > 0);
  CHECK(r.transition_hexes > 0);
  CHECK(r.voxel_hexes == r.level_hexes[0]);
  // The grading measured on the mesh itself: level of each exact cube (side 1, 2, 4 mm -> 0, 1, 2),
  // and at every vertex the levels of the exact cubes round it differ by at most one.
  std::vector<int> lo(m.vertices.size(), 99), hi(m.vertices.size(), -1);
  std::map<int, int64_t> per_level;
  for (std::size_t h = 0; h < m.hexes.size(); ++h) {
    const double s = cube_side(m, h);
    if (s == 0) continue;
    const int k = static_cast<int>(std::lround(std::log2(s)));
    if (k < 0 || std::abs(s - std::exp2(k)) > 1e-9) continue;  // a small cube in a transition
    per_level[k]++;
    for (int32_t c : m.hexes[h]) {
      lo[static_cast<std::size_t>(c)] = std::min(lo[static_cast<std::size_t>(c)], k);
      hi[static_cast<std::size_t>(c)] = std::max(hi[static_cast<std::size_t>(c)], k);
    }
  }
  int64_t jumps = 0;
  for (std::size_t c = 0; c < m.vertices.size(); ++c) jumps += hi[c] >= 0 && hi[c] - lo[c] > 1;
  CHECK(jumps == 0);
  CHECK(per_level[0] == r.level_hexes[0]);
  CHECK(per_level[1] == r.level_hexes[1]);
  CHECK(per_level[2] == r.level_hexes[2]);
  // Every material boundary quad lies on a voxel cube, as in the uniform mesh: the boundary area is the
  // voxel model's (count of unit quads on the boundary = voxel faces between the ball and outside).
  int64_t voxel_faces = 0;
  for (int64_t z = 0; z < 56; ++z)
    for (int64_t y = 0; y < 56; ++y)
      for (int64_t x = 0; x < 56; ++x) {
        if (v.at(x, y, z) != 1) continue;
        for (int a = 0; a < 3; ++a)
          for (int s = -1; s <= 1; s += 2) {
            std::array<int64_t, 3> q{x, y, z};
            q[static_cast<std::size_t>(a)] += s;
            voxel_faces += !v.grid.contains(q[0], q[1], q[2]) || v.at(q[0], q[1], q[2]) != 1;
          }
      }
  const auto chk = core::check_hex_mesh(m);
  CHECK(chk.boundary_faces == voxel_faces);
}

TEST_CASE("octree hex mesh of a sphere passes the checker with volumes within 2%, fewer hexes than uniform and the issue's quality bounds", "[mesh_hex_octree]") {
  const LabelVolume v = ball(48, 20);
  mesh::MeshHexOctreeReport r;
  const HexMesh m = mesh::mesh_hex_octree(v, {}, &r);
  require_valid(m);
  require_volumes(r, 0.02);
  mesh::MeshHexReport u;
  mesh::mesh_hex(v, {}, &u);
  mesh::MeshHexAdaptiveReport a;
  mesh::mesh_hex_adaptive(v, {}, &a);
  WARN("sphere r=20: octree " << r.quality.elements << " hexes (" << r.hexes_before_pillow << " before pillowing, "
       << r.voxel_hexes << " voxel cubes), sheets " << a.quality.elements << ", uniform " << u.quality.elements << "; SJ min "
       << r.quality.scaled_jacobian_min << " (uniform " << u.quality.scaled_jacobian_min << "), condition max " << r.quality.condition_max);
  CHECK(r.quality.elements < u.quality.elements);
  CHECK(r.pillowing.pillowed_faces > 0);
  CHECK(r.quality.inverted == 0);
  CHECK(r.quality.scaled_jacobian_min >= 0.3);
  CHECK(r.quality.condition_max <= 10);
}

TEST_CASE("octree hex mesh of two nested shells passes the checker with volumes within 2% and fewer hexes than uniform", "[mesh_hex_octree]") {
  const LabelVolume v = test::nested_balls(64, 28, 17);
  mesh::MeshHexOctreeReport r;
  const HexMesh m = mesh::mesh_hex_octree(v, {}, &r);
  require_valid(m);
  require_volumes(r, 0.02);
  mesh::MeshHexReport u;
  mesh::mesh_hex(v, {}, &u);
  WARN("nested balls 64^3: octree " << r.quality.elements << " hexes, uniform " << u.quality.elements << "; SJ min "
       << r.quality.scaled_jacobian_min << ", condition max " << r.quality.condition_max);
  CHECK(r.quality.materials.size() == 2);
  CHECK(r.quality.elements < u.quality.elements);
  CHECK(r.quality.inverted == 0);
  CHECK(r.quality.scaled_jacobian_min >= 0.3);
  CHECK(r.quality.condition_max <= 10);
}

TEST_CASE("octree hex meshes of random label blobs pass the checker with volumes within 2%", "[mesh_hex_octree]") {
  for (unsigned seed : {1u, 2u, 3u}) {
    INFO("seed " << seed);
    const LabelVolume b = test::random_blobs(20, 3, seed);
    LabelVolume v = test::label_grid(40, 40, 40);
    for (int64_t z = 0; z < 20; ++z)
      for (int64_t y = 0; y < 20; ++y)
        for (int64_t x = 0; x < 20; ++x) v.at(x + 10, y + 10, z + 10) = b.at(x, y, z);
    for (int levels : {1, 2, 3}) {
      for (int margin : {1, 2}) {
        INFO("levels " << levels << " margin " << margin);
        mesh::MeshHexOctreeParams p;
        p.levels = levels;
        p.margin = margin;
        mesh::MeshHexOctreeReport r;
        const HexMesh m = mesh::mesh_hex_octree(v, p, &r);
        require_valid(m);
        require_volumes(r, 0.02);
        CHECK(r.quality.inverted == 0);
      }
    }
  }
}

TEST_CASE("octree hex mesh, its quality and its checker's report with examples are the same on 1 thread as on all", "[mesh_hex_octree][threads]") {
  // 64³ nested balls: about 150 k hexes, so every parallel loop (32 k-hex chunks, parallel sorts) splits.
  const LabelVolume v = test::nested_balls(64, 28, 17);
  struct Run {
    HexMesh mesh, broken;
    int64_t inverted = 0;
    core::HexQualityReport quality;
    core::HexMeshCheckReport check, broken_check;
  };
  auto run = [&] {
    Run r;
    r.mesh = mesh::mesh_hex_octree(v, {});
    r.quality = core::measure_hex_quality(r.mesh);
    r.check = core::check_hex_mesh(r.mesh);
    // Invert hexes spread over the chunks (top and bottom faces swapped) and duplicate a vertex: the
    // checker's first examples must be the serial loop's, in hex order.
    r.broken = r.mesh;
    for (std::size_t h = 5; h < r.broken.hexes.size(); h += r.broken.hexes.size() / 7)
      std::swap_ranges(r.broken.hexes[h].begin(), r.broken.hexes[h].begin() + 4, r.broken.hexes[h].begin() + 4), r.inverted++;
    r.broken.vertices.push_back(r.broken.vertices[0]);
    core::HexMeshCheckParams cp;
    cp.max_examples = 5;
    r.broken_check = core::check_hex_mesh(r.broken, cp);
    return r;
  };
  const Run all = run();
  Run one;
  {
    tbb::global_control serial(tbb::global_control::max_allowed_parallelism, 1);
    one = run();
  }
  REQUIRE(all.mesh.hexes.size() > 100000);
  CHECK(all.mesh.vertices == one.mesh.vertices);
  CHECK(all.mesh.hexes == one.mesh.hexes);
  CHECK(all.mesh.materials == one.mesh.materials);
  const auto& qa = all.quality;
  const auto& qo = one.quality;
  CHECK(qa.inverted == qo.inverted);
  CHECK(qa.scaled_jacobian_min == qo.scaled_jacobian_min);
  CHECK(qa.scaled_jacobian_mean == qo.scaled_jacobian_mean);  // sums over fixed chunks: bit-identical
  CHECK(qa.condition_max == qo.condition_max);
  CHECK(qa.volume == qo.volume);
  CHECK(qa.scaled_jacobian_histogram == qo.scaled_jacobian_histogram);
  REQUIRE(qa.materials.size() == 2);
  for (std::size_t k = 0; k < 2; ++k) {
    CHECK(qa.materials[k].material == qo.materials[k].material);
    CHECK(qa.materials[k].elements == qo.materials[k].elements);
    CHECK(qa.materials[k].volume == qo.materials[k].volume);
  }
  CHECK(all.check.ok());
  CHECK(all.check.doublets == one.check.doublets);
  CHECK(all.check.boundary_faces == one.check.boundary_faces);
  CHECK(all.check.interface_faces == one.check.interface_faces);
  const auto& ba = all.broken_check;
  CHECK(ba.non_positive_hexes == all.inverted);
  CHECK(all.inverted >= 7);
  CHECK(ba.duplicate_vertices == 1);
  CHECK(ba.unused_vertices == 1);
  CHECK(ba.non_positive_hexes == one.broken_check.non_positive_hexes);
  CHECK(ba.misoriented_faces == one.broken_check.misoriented_faces);
  CHECK(ba.misoriented_faces > 0);
  REQUIRE(ba.examples.size() == 5);
  REQUIRE(one.broken_check.examples.size() == 5);
  for (std::size_t k = 0; k < 5; ++k) {
    CHECK(ba.examples[k].kind == one.broken_check.examples[k].kind);
    CHECK(ba.examples[k].detail == one.broken_check.examples[k].detail);
  }
  // The first examples are the inverted hexes, in hex order.
  CHECK(ba.examples[0].kind == "non_positive_hex");
  CHECK(ba.examples[0].detail.rfind("hex 5 ", 0) == 0);
}

TEST_CASE("octree levels 0 is the voxel mesh and bad parameters are refused", "[mesh_hex_octree]") {
  const LabelVolume v = ball(12, 4);
  mesh::MeshHexOctreeParams p;
  p.levels = 0;
  p.hex.pillow = false;
  p.hex.optimize = false;
  p.hex.mass_centre_weight = 0;
  mesh::MeshHexOctreeReport r;
  const HexMesh m = mesh::mesh_hex_octree(v, p, &r);
  require_valid(m);
  CHECK(r.voxel_hexes == r.contour.materials[0].voxels);
  CHECK(static_cast<int64_t>(m.hexes.size()) == r.contour.materials[0].voxels);
  p.levels = 6;
  CHECK_THROWS_AS(mesh::mesh_hex_octree(v, p), Error);
  p.levels = 2;
  p.margin = 0;
  CHECK_THROWS_AS(mesh::mesh_hex_octree(v, p), Error);
  p.margin = 1;
  p.transition = {0.2, 0.3, 0.1};
  CHECK_THROWS_AS(mesh::mesh_hex_octree(v, p), Error);
  p.transition = {0.5, 0.3, 0.1};
  CHECK_THROWS_AS(mesh::mesh_hex_octree(v, p), Error);
}

TEST_CASE("octree hex mesh of the BrainWeb phantom (CSF/GM/WM) at step 3 passes the checker with volumes within 2% and the issue's quality bounds", "[mesh_hex_octree][data]") {
  const auto file = test::shared_data_file("brainweb/phantom_1.0mm_normal_crisp.rawb.gz");
  if (file.empty()) HEWMESH_SKIP("../shared/data/brainweb/phantom_1.0mm_normal_crisp.rawb.gz not found");
  io::ReadOptions ro;
  ro.raw.dims = std::array<int64_t, 3>{181, 217, 181};
  LabelVolume l = io::read_labels(file, ro);
  for (auto& x : l.data) x = x == 1 ? 1 : (x == 2 || x == 8) ? 2 : x == 3 ? 3 : 0;
  const LabelVolume d = mesh::downsample_labels(l, 3);
  mesh::MeshHexOctreeReport r;
  const HexMesh m = mesh::mesh_hex_octree(d, {}, &r);
  require_valid(m);
  require_volumes(r, 0.02);
  CHECK(r.quality.inverted == 0);
  int64_t voxels = 0;
  for (const auto& s : r.contour.materials) voxels += s.voxels;
  WARN("phantom step 3 octree: " << r.quality.elements << " hexes (voxels " << voxels << "), SJ min "
       << r.quality.scaled_jacobian_min << ", condition max " << r.quality.condition_max << ", " << r.seconds << " s");
  // No fewer hexes than voxels here: 89.8% of the voxels touch another label at this step
  // (bench_hex_adaptive_bound), so every voxel lies in a refined cube.
  CHECK(r.hexes_before_pillow <= voxels);
  CHECK(r.quality.scaled_jacobian_min >= 0.3);
  CHECK(r.quality.condition_max <= 10);
}

// Measurement, hidden from ctest: `test_engine "[hexoct_ratio]"` prints hexes, quality and seconds of
// the octree, sheets and uniform meshes of nested balls in a 96³ grid (outer radius 40, inner 25).
TEST_CASE("octree vs sheets vs uniform hex counts on large nested balls", "[.][hexoct_ratio]") {
  const LabelVolume v = test::nested_balls(96, 40, 25);
  mesh::MeshHexOctreeReport r;
  const HexMesh m = mesh::mesh_hex_octree(v, {}, &r);
  require_valid(m);
  require_volumes(r, 0.02);
  mesh::MeshHexAdaptiveReport a;
  mesh::mesh_hex_adaptive(v, {}, &a);
  mesh::MeshHexReport u;
  mesh::mesh_hex(v, {}, &u);
  WARN("nested balls 96^3: octree " << r.quality.elements << " hexes (SJ min " << r.quality.scaled_jacobian_min
       << ", condition max " << r.quality.condition_max << ", " << r.seconds << " s), sheets " << a.quality.elements
       << ", uniform " << u.quality.elements << " (SJ min " << u.quality.scaled_jacobian_min << "), ratio "
       << static_cast<double>(u.quality.elements) / static_cast<double>(r.quality.elements));
  CHECK(r.quality.elements < u.quality.elements);
}
