// The tet count estimate (tet_mesh_size.h) against the meshes dual_contour_tet makes: the grid-edge count
// within 10% of the mesh's tets on smooth shapes and seeded blobs and at most 25% under on
// ambiguity-heavy noise (whose cells the repairs extrude), with and without the background; the estimate
// with its margin never below the mesh on the smooth ones.
#include <catch2/catch.hpp>
#include <hewmesh/mesh/dual_contour_tet.h>
#include <hewmesh/mesh/tet_mesh_size.h>

#include <cmath>
#include <string>

#include "hex_shapes.h"
#include "improve_meshes.h"

using namespace hewmesh;

namespace {

void check_estimate(const std::string& what, const LabelVolume& labels, bool background, bool at_least, double under = 0.1) {
  mesh::DualContourTetParams p;
  p.mesh_background = background;
  const TetMesh m = mesh::dual_contour_tet(labels, p);
  const mesh::TetMeshSize s = mesh::estimate_tet_mesh_size(labels, background);
  const auto tets = static_cast<double>(m.tets.size());
  INFO(what << (background ? " with the background" : "") << ": " << s.edge_tets << " from the edges, " << s.bridged_faces << " bridged faces, " << s.tets
            << " estimated, " << m.tets.size() << " made");
  CHECK(static_cast<double>(s.edge_tets) <= 1.1 * tets);
  CHECK(static_cast<double>(s.edge_tets) >= (1 - under) * tets);
  CHECK(s.tets == static_cast<int64_t>(std::ceil(static_cast<double>(s.edge_tets) * mesh::kTetCountMargin)));
  if (at_least) CHECK(static_cast<double>(s.tets) >= tets);
  int64_t meshed = 0;
  for (uint16_t l : labels.data) meshed += background || l != 0;
  CHECK(s.meshed_voxels == meshed);
}

}  // namespace

TEST_CASE("the tet count estimate is within 10% of the mesh dual contouring makes, 25% under on noise", "[mesh][size]") {
  check_estimate("nested spheres", test::nested_spheres(40, 8, 16), false, true);
  check_estimate("nested spheres", test::nested_spheres(40, 8, 16), true, true);
  check_estimate("seeded blobs", test::random_blobs(36, 4, 3), false, true);
  check_estimate("noise blobs", test::random_blobs(int64_t{24}, 3, 5u), false, false, 0.25);
  check_estimate("noise blobs", test::random_blobs(int64_t{24}, 3, 5u), true, false, 0.25);
}

TEST_CASE("an empty volume estimates no tets", "[mesh][size]") {
  const LabelVolume v(Grid::axis_aligned({8, 8, 8}, {1, 1, 1}));
  const mesh::TetMeshSize s = mesh::estimate_tet_mesh_size(v);
  CHECK(s.tets == 0);
  CHECK(s.meshed_voxels == 0);
  CHECK(mesh::estimate_tet_mesh_size(v, true).tets > 0);
}
