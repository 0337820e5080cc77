// Intersecting surface faces (engine/mesh/surface_intersections): the triangle–triangle test on hand-made
// pairs (crossing, touching, sharing a vertex or an edge, coplanar, nearly parallel) and the grid search on
// generated meshes (a dual-contoured embedded mesh has none; a sheet pushed through another has some).
#include <catch2/catch.hpp>
#include <hewmesh/mesh/dual_contour_tet.h>
#include <hewmesh/core/surface_intersections.h>

#include "flow_shapes.h"

#include <random>

using namespace hewmesh;
using Eigen::Vector3d;
using Tri = std::array<Vector3d, 3>;

namespace {

bool cross(const Tri& p, const Tri& q, std::array<int32_t, 3> pi = {0, 1, 2}, std::array<int32_t, 3> qi = {3, 4, 5}) {
  const bool a = core::triangles_intersect(p, pi, q, qi), b = core::triangles_intersect(q, qi, p, pi);
  CHECK(a == b);  // symmetric
  return a;
}

const Tri kFlat{Vector3d(0, 0, 0), Vector3d(2, 0, 0), Vector3d(0, 2, 0)};

}  // namespace

TEST_CASE("a triangle piercing another intersects it, one beside or above it does not", "[mesh][intersections]") {
  CHECK(cross(kFlat, {Vector3d(0.5, 0.5, -1), Vector3d(0.5, 0.5, 1), Vector3d(3, 3, 0.2)}));
  CHECK(cross(kFlat, {Vector3d(0.3, 0.3, -1), Vector3d(0.6, 0.3, 1), Vector3d(0.3, 0.6, 1)}));
  CHECK_FALSE(cross(kFlat, {Vector3d(0, 0, 0.1), Vector3d(2, 0, 0.1), Vector3d(0, 2, 0.5)}));   // above
  CHECK_FALSE(cross(kFlat, {Vector3d(2, 2, -1), Vector3d(2, 2, 1), Vector3d(3, 3, 0)}));        // beside, crossing its plane
  CHECK_FALSE(cross(kFlat, {Vector3d(5, 0, -1), Vector3d(5, 0, 1), Vector3d(5, 2, 0)}));
}

TEST_CASE("nearly parallel triangles intersect only when they really cross", "[mesh][intersections]") {
  // A tilt of 1e-6 rad crossing z = 0 at y = 0.5: crosses; the same tilt lifted by 1e-5: clear.
  const double e = 1e-6;
  CHECK(cross(kFlat, {Vector3d(-1, -1, -1.5 * e), Vector3d(3, -1, -1.5 * e), Vector3d(-1, 3, 2.5 * e)}));
  CHECK_FALSE(cross(kFlat, {Vector3d(-1, -1, -1.5 * e + 1e-5), Vector3d(3, -1, -1.5 * e + 1e-5), Vector3d(-1, 3, 2.5 * e + 1e-5)}));
}

TEST_CASE("coplanar triangles without a shared vertex intersect when they overlap or touch", "[mesh][intersections]") {
  CHECK(cross(kFlat, {Vector3d(0.5, 0.5, 0), Vector3d(3, 0.5, 0), Vector3d(0.5, 3, 0)}));    // overlapping
  CHECK(cross(kFlat, {Vector3d(0.2, 0.2, 0), Vector3d(0.5, 0.2, 0), Vector3d(0.2, 0.5, 0)}));  // inside
  CHECK_FALSE(cross(kFlat, {Vector3d(1.5, 1.5, 0), Vector3d(3, 1.5, 0), Vector3d(1.5, 3, 0)}));  // beside the hypotenuse
}

TEST_CASE("triangles sharing an edge intersect only when they fold onto each other", "[mesh][intersections]") {
  // Shared edge (0,0,0)–(2,0,0) as indices 0, 1.
  const std::array<int32_t, 3> pi{0, 1, 2}, qi{0, 1, 7};
  CHECK_FALSE(cross(kFlat, {Vector3d(0, 0, 0), Vector3d(2, 0, 0), Vector3d(1, -1, 0)}, pi, qi));  // flat, other side
  CHECK_FALSE(cross(kFlat, {Vector3d(0, 0, 0), Vector3d(2, 0, 0), Vector3d(1, 1, 1)}, pi, qi));   // a 45° crease
  CHECK_FALSE(cross(kFlat, {Vector3d(0, 0, 0), Vector3d(2, 0, 0), Vector3d(1, 1, 1e-3)}, pi, qi));  // a sharp crease is still embedded
  CHECK(cross(kFlat, {Vector3d(0, 0, 0), Vector3d(2, 0, 0), Vector3d(1, 0.5, 0)}, pi, qi));  // folded flat onto it
}

TEST_CASE("triangles sharing a vertex intersect when an opposite edge passes through the other", "[mesh][intersections]") {
  const std::array<int32_t, 3> pi{0, 1, 2}, qi{0, 8, 9};
  // Fan neighbours around the shared corner: not intersecting.
  CHECK_FALSE(cross(kFlat, {Vector3d(0, 0, 0), Vector3d(-1, 2, 0), Vector3d(-2, -1, 0)}, pi, qi));
  CHECK_FALSE(cross(kFlat, {Vector3d(0, 0, 0), Vector3d(-1, 2, 1), Vector3d(-2, -1, 1)}, pi, qi));
  // A triangle from the corner through the middle of the other: its far part pokes through.
  CHECK(cross(kFlat, {Vector3d(0, 0, 0), Vector3d(0.8, 0.8, -1), Vector3d(0.8, 0.8, 1)}, pi, qi));
  // Touching only at the corner but crossing the plane there: not intersecting.
  CHECK_FALSE(cross(kFlat, {Vector3d(0, 0, 0), Vector3d(-1, -1, -1), Vector3d(-1, -0.5, 1)}, pi, qi));
  // Coplanar with overlapping wedges at the shared corner: intersecting; opposite wedges: not.
  CHECK(cross(kFlat, {Vector3d(0, 0, 0), Vector3d(1, 0.2, 0), Vector3d(0.2, 1, 0)}, pi, qi));
  CHECK_FALSE(cross(kFlat, {Vector3d(0, 0, 0), Vector3d(-1, 0, 0), Vector3d(0, -1, 0)}, pi, qi));
  // The same wedge, longer: intersecting.
  CHECK(cross(kFlat, {Vector3d(0, 0, 0), Vector3d(4, 0, 0), Vector3d(0, 4, 0)}, pi, qi));
}

TEST_CASE("a dual-contoured mesh of two materials has no intersecting surface faces", "[mesh][intersections]") {
  const test::Sphere s{Vector3d(11.6, 11.3, 11.45), 9.0};
  LabelVolume v = test::voxelise(24, [&](const Vector3d& p) { return s.inside(p); });
  for (int z = 0; z < 24; ++z)
    for (int y = 0; y < 24; ++y)
      for (int x = 0; x < 24; ++x)
        if (v.at(x, y, z) && (Vector3d(x, y, z) - s.centre).norm() <= 5.0) v.at(x, y, z) = 2;
  const TetMesh m = mesh::dual_contour_tet(v);
  const auto r = core::find_tet_surface_intersections(m);
  CHECK(r.search.faces > 1000);
  CHECK(r.search.candidate_pairs > r.search.faces);  // neighbours are tested
  CHECK(r.search.count() == 0);
  CHECK(r.interface_interface == 0);
}

TEST_CASE("two slabs across a one-voxel gap: pushing one wall through the other gives intersections, found by the grid as by brute force",
          "[mesh][intersections]") {
  // Label 1 in x ∈ [2, 6] and x ∈ [8, 12] (voxel centres), background between: two walls 2 voxels apart.
  LabelVolume v = test::voxelise(15, [](const Vector3d& p) {
    const bool slab = (p.x() >= 2 && p.x() <= 6) || (p.x() >= 8 && p.x() <= 12);
    return slab && p.y() >= 2 && p.y() <= 12 && p.z() >= 2 && p.z() <= 12;
  });
  TetMesh m = mesh::dual_contour_tet(v);
  REQUIRE(core::find_tet_surface_intersections(m).search.count() == 0);
  // Push the left slab's right wall (x near 6.5) 1.5 voxels to the right, through the other slab's wall.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.05, 0.05);
  const std::vector<std::array<int32_t, 3>> faces = core::tet_surface_faces(m);
  std::vector<uint8_t> wall(m.vertices.size(), 0);
  for (const auto& f : faces)
    for (int32_t i : f) {
      const Vector3d& x = m.vertices[static_cast<std::size_t>(i)];
      if (std::abs(x.x() - 6.5) < 0.3 && x.y() > 3 && x.y() < 11 && x.z() > 3 && x.z() < 11) wall[static_cast<std::size_t>(i)] = 1;
    }
  for (std::size_t i = 0; i < m.vertices.size(); ++i)
    if (wall[i]) m.vertices[i].x() += 1.5 + jitter(rng);
  const auto grid = core::find_surface_intersections(m.vertices, faces);
  CHECK(grid.count() > 10);
  // Brute force over the faces near the walls gives the same pairs.
  std::vector<core::SurfaceFacePair> brute;
  std::vector<std::size_t> near;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    double x = 0;
    for (int32_t i : faces[f]) x += m.vertices[static_cast<std::size_t>(i)].x() / 3;
    if (x > 5 && x < 9.5) near.push_back(f);
  }
  for (std::size_t a = 0; a < near.size(); ++a)
    for (std::size_t b = a + 1; b < near.size(); ++b) {
      const auto& fa = faces[near[a]];
      const auto& fb = faces[near[b]];
      const Tri pa{m.vertices[static_cast<std::size_t>(fa[0])], m.vertices[static_cast<std::size_t>(fa[1])], m.vertices[static_cast<std::size_t>(fa[2])]};
      const Tri pb{m.vertices[static_cast<std::size_t>(fb[0])], m.vertices[static_cast<std::size_t>(fb[1])], m.vertices[static_cast<std::size_t>(fb[2])]};
      if (core::triangles_intersect(pa, fa, pb, fb)) brute.push_back({static_cast<int32_t>(near[a]), static_cast<int32_t>(near[b]), Vector3d::Zero()});
    }
  REQUIRE(brute.size() == grid.count());
  for (std::size_t k = 0; k < brute.size(); ++k) {
    CHECK(brute[k].a == grid.pairs[k].a);
    CHECK(brute[k].b == grid.pairs[k].b);
  }
  // Testing only the faces of the moved wall finds the same pairs; testing faces far away finds none.
  std::vector<uint8_t> active(faces.size(), 0), far(faces.size(), 0);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    for (int32_t i : faces[f]) active[f] |= wall[static_cast<std::size_t>(i)];
    far[f] = m.vertices[static_cast<std::size_t>(faces[f][0])].x() < 3;
  }
  CHECK(core::find_surface_intersections(m.vertices, faces, &active).count() == grid.count());
  CHECK(core::find_surface_intersections(m.vertices, faces, &far).count() == 0);
}
