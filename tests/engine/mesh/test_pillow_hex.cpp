#include "hex_shapes.h"

#include <hewmesh/core/check_hex_mesh.h>
#include <hewmesh/mesh/dual_contour_hex.h>
#include <hewmesh/core/hex_topology.h>
#include <hewmesh/mesh/pillow_hex.h>
#include <hewmesh/core/hex_quality.h>

#include <catch2/catch.hpp>

using namespace hewmesh;

namespace {

// Blocky cases whose voxel hex meshes are full of doublets.
std::vector<std::pair<const char*, LabelVolume>> doublet_cases() {
  std::vector<std::pair<const char*, LabelVolume>> out;
  LabelVolume cube = test::label_grid(4, 4, 4);
  for (int z = 1; z < 3; ++z)
    for (int y = 1; y < 3; ++y)
      for (int x = 1; x < 3; ++x) cube.at(x, y, z) = 1;
  out.emplace_back("2x2x2 cube", cube);
  LabelVolume rod = test::label_grid(7, 3, 3);
  for (int x = 0; x < 7; ++x) rod.at(x, 1, 1) = x < 4 ? 1 : 2;  // one voxel thick, two materials
  out.emplace_back("two-material rod", rod);
  LabelVolume stairs = test::label_grid(6, 6, 6);
  for (int z = 0; z < 6; ++z)
    for (int y = 0; y < 6; ++y)
      for (int x = 0; x < 6; ++x) stairs.at(x, y, z) = x + y + z < 6 ? 1 : (x + y < 7 ? 2 : 3);
  out.emplace_back("staircase of three materials", stairs);
  out.emplace_back("random blobs", test::random_blobs(12, 3, 7));
  return out;
}

}  // namespace

TEST_CASE("pillowing removes every doublet and keeps the mesh conforming and volumes unchanged", "[pillow_hex]") {
  for (auto& [name, labels] : doublet_cases()) {
    INFO(name);
    mesh::DualContourHexParams dp;
    dp.mass_centre_weight = 0;  // voxel cubes: exact, easy to compare
    HexMesh m = mesh::dual_contour_hex(labels, dp);
    const auto before = core::measure_hex_quality(m);
    const int64_t doublets = core::count_doublets(m);
    CHECK(doublets > 0);
    mesh::PillowHexReport r;
    mesh::pillow_hex(m, {}, &r);
    CHECK(r.doublets_before == doublets);
    CHECK(r.doublets_after == 0);
    CHECK(core::count_doublets(m) == 0);
    CHECK(r.pillowed_faces > 0);
    CHECK(r.non_positive_hexes == 0);
    const auto c = core::check_hex_mesh(m);
    INFO(c.summary());
    CHECK(c.ok());
    const auto after = core::measure_hex_quality(m);
    CHECK(after.elements == before.elements + r.pillowed_faces);
    CHECK(after.inverted == 0);
    REQUIRE(after.materials.size() == before.materials.size());
    for (std::size_t i = 0; i < after.materials.size(); ++i)
      CHECK(after.materials[i].volume == Approx(before.materials[i].volume).epsilon(1e-9));
  }
}

TEST_CASE("each boundary quad of a lone voxel gets one pillow hex around a shrunken core", "[pillow_hex]") {
  LabelVolume v = test::label_grid(3, 3, 3);
  v.at(1, 1, 1) = 5;
  mesh::DualContourHexParams dp;
  dp.mass_centre_weight = 0;
  HexMesh m = mesh::dual_contour_hex(v, dp);
  mesh::PillowHexReport r;
  mesh::pillow_hex(m, {}, &r);
  CHECK(r.pillowed_faces == 6);
  CHECK(r.new_vertices == 8);
  CHECK(m.hex_count() == 7);
  CHECK(m.vertex_count() == 16);
  CHECK(core::measure_hex_quality(m).scaled_jacobian_min > 0.5);
  CHECK(core::check_hex_mesh(m).ok());
}

TEST_CASE("pillow hexes around staircase corners, edges and L-shaped steps of voxel cubes keep a scaled Jacobian "
          "of at least 0.35", "[pillow_hex]") {
  // An L of three voxels (its centre vertex has five boundary quads: three coplanar, two at the side),
  // a convex and a concave corner, on a voxel-cube mesh: a mean of the quad normals would lean the
  // L's centre copy towards the coplanar quads (direction (1, 1, 3)/√11) and shear the side quads'
  // pillow hexes to a scaled Jacobian of about 0.3; the sum of the distinct directions does not.
  LabelVolume v = test::label_grid(5, 5, 4);
  for (int z = 1; z < 3; ++z)
    for (int y = 1; y < 4; ++y)
      for (int x = 1; x < 4; ++x) v.at(x, y, z) = (x < 3 || y < 3) ? 1 : 0;
  v.at(1, 1, 3) = 1;
  mesh::DualContourHexParams dp;
  dp.mass_centre_weight = 0;
  HexMesh m = mesh::dual_contour_hex(v, dp);
  mesh::PillowHexReport r;
  mesh::pillow_hex(m, {}, &r);
  CHECK(r.doublets_before > 0);
  CHECK(r.doublets_after == 0);
  CHECK(core::check_hex_mesh(m).ok());
  const auto q = core::measure_hex_quality(m);
  INFO("min scaled Jacobian " << q.scaled_jacobian_min);
  CHECK(q.scaled_jacobian_min >= 0.35);
}

TEST_CASE("pillowing a one-voxel plate on anisotropic voxels: the copies of its two faces stay apart", "[pillow_hex]") {
  // A plate of material 1 one voxel thick across x, in material 2, on 1 x 1 x 3 mm voxels (a 3 mm-slice
  // scan). The mean edge of its x-facing quads is 2 mm, so copies going a quarter of it inwards from both
  // faces would meet in the plate's middle (coincident vertices and flat pillow hexes, as on the real
  // BrainWeb 3 mm head's skull); each copy may go only a quarter of the 1 mm edge it moves along.
  LabelVolume v(Grid::axis_aligned({7, 6, 6}, {1, 1, 3}), 0);
  for (int z = 1; z < 5; ++z)
    for (int y = 1; y < 5; ++y)
      for (int x = 1; x < 6; ++x) v.at(x, y, z) = x == 3 ? 1 : 2;
  mesh::DualContourHexParams dp;
  dp.mass_centre_weight = 0;
  HexMesh m = mesh::dual_contour_hex(v, dp);
  const auto before = core::measure_hex_quality(m);
  mesh::PillowHexReport r;
  mesh::pillow_hex(m, {}, &r);
  CHECK(r.non_positive_hexes == 0);
  const auto c = core::check_hex_mesh(m);
  INFO(c.summary());
  CHECK(c.ok());
  const auto q = core::measure_hex_quality(m);
  CHECK(q.inverted == 0);
  CHECK(q.scaled_jacobian_min > 0.3);
  for (std::size_t i = 0; i < q.materials.size(); ++i)
    CHECK(q.materials[i].volume == Approx(before.materials[i].volume).epsilon(1e-9));
}
