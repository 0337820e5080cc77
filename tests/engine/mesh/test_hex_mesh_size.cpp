// The hex count estimate (hex_mesh_size.h) against the meshes mesh_hex makes: one hex per meshed voxel
// and a pillow hex per boundary quad of each material; within 3% on smooth shapes and seeded blobs (the
// manifold repair relabels a few voxels first), exact without the repair's work (a box), with and
// without pillowing and the background.
#include <catch2/catch.hpp>
#include <hewmesh/mesh/hex_mesh_size.h>
#include <hewmesh/mesh/mesh_hex.h>

#include <cmath>
#include <string>

#include "hex_shapes.h"
#include "improve_meshes.h"

using namespace hewmesh;

namespace {

void check_estimate(const std::string& what, const LabelVolume& labels, bool background, bool pillow, double within) {
  mesh::MeshHexParams p;
  p.contour.mesh_background = background;
  p.pillow = pillow;
  const HexMesh m = mesh::mesh_hex(labels, p);
  const mesh::HexMeshSize s = mesh::estimate_hex_mesh_size(labels, background, pillow);
  const auto hexes = static_cast<double>(m.hexes.size());
  INFO(what << (background ? " with the background" : "") << (pillow ? "" : " unpillowed") << ": " << s.meshed_voxels << " voxels, "
            << s.pillow_quads << " pillow quads, " << s.hexes << " estimated, " << m.hexes.size() << " made");
  CHECK(std::abs(static_cast<double>(s.hexes) - hexes) <= within * hexes);
  CHECK(s.hexes == s.meshed_voxels + s.pillow_quads);
  if (!pillow) CHECK(s.pillow_quads == 0);
  int64_t meshed = 0;
  for (uint16_t l : labels.data) meshed += background || l != 0;
  CHECK(s.meshed_voxels == meshed);
}

}  // namespace

TEST_CASE("the hex count estimate is within 3% of the mesh mesh_hex makes, and exact on a box", "[mesh][size]") {
  for (bool pillow : {true, false}) {
    check_estimate("nested spheres", test::nested_spheres(32, 7, 13), false, pillow, 0.03);
    check_estimate("nested spheres", test::nested_spheres(32, 7, 13), true, pillow, 0.03);
    check_estimate("seeded blobs", test::random_blobs(30, 4, 3), false, pillow, 0.03);
  }
  // A box of one label inside the background: nothing to repair, so the count is exact (6 faces of
  // 10 x 8 x 6 voxels: 2 (80 + 60 + 48) pillow quads).
  LabelVolume box(Grid::axis_aligned({16, 14, 12}, {1, 1, 1}));
  for (int64_t z = 3; z < 9; ++z)
    for (int64_t y = 3; y < 11; ++y)
      for (int64_t x = 3; x < 13; ++x) box.at(x, y, z) = 1;
  const mesh::HexMeshSize s = mesh::estimate_hex_mesh_size(box);
  CHECK(s.meshed_voxels == 480);
  CHECK(s.pillow_quads == 376);
  CHECK(static_cast<std::size_t>(s.hexes) == mesh::mesh_hex(box).hexes.size());
}

TEST_CASE("an empty volume estimates no hexes, and with the background meshed its voxels and border quads", "[mesh][size]") {
  const LabelVolume v(Grid::axis_aligned({8, 8, 8}, {1, 1, 1}));
  CHECK(mesh::estimate_hex_mesh_size(v).hexes == 0);
  const mesh::HexMeshSize b = mesh::estimate_hex_mesh_size(v, true);
  CHECK(b.meshed_voxels == 512);
  CHECK(b.pillow_quads == 6 * 64);
}
