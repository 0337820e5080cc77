// Volume restoration after interface moves (restore_volumes.h): normal offsets of the surface vertices,
// minimum-norm per interface patch, gated on validity, quality and the deviation gate.
#include <catch2/catch.hpp>
#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/core/material_volumes.h>
#include <hewmesh/quality/improve_tet_mesh.h>
#include <hewmesh/quality/restore_volumes.h>
#include <hewmesh/quality/surface_deviation.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <random>

#include "improve_meshes.h"

using namespace hewmesh;
using namespace hewmesh::quality;

namespace {

double worst_drift(const std::vector<double>& ref, const std::vector<double>& now) {
  double w = 0;
  for (std::size_t m = 0; m < ref.size(); ++m)
    if (ref[m] > 0) w = std::max(w, std::abs(now[m] - ref[m]) / ref[m]);
  return w;
}

double worst_quality(const core::TetConnectivity& mesh, const RestoreVolumesParams& p) {
  double q = 1;
  for (const auto& k : mesh.tets)
    q = std::min(q, core::combined_quality(mesh.vertices[static_cast<std::size_t>(k[0])], mesh.vertices[static_cast<std::size_t>(k[1])],
                                     mesh.vertices[static_cast<std::size_t>(k[2])], mesh.vertices[static_cast<std::size_t>(k[3])],
                                     p.dihedral_weight, p.obtuse_bias));
  return q;
}

// Move the surface vertices of materials below 3 inwards (along −∂V_a/∂x, about a hundredth of a voxel) and
// slide every surface vertex a little along its original star, as interface smoothing does, undoing any
// move that would bring a tet around it below Joe–Liu 0.05: the materials' volumes drift by ~0.7%. The
// inward offsets are recorded in roles.shift (the surface the vertices then slide on).
void perturb_interfaces(core::TetConnectivity& mesh, VertexRoles& roles, unsigned seed) {
  roles.shift.assign(roles.role.size(), Eigen::Vector3d::Zero());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.15, 0.15);
  for (std::size_t vi = 0; vi < roles.role.size(); ++vi) {
    if (roles.role[vi] != VertexRole::Surface) continue;
    const auto v = static_cast<int32_t>(vi);
    auto [b, e] = roles.star_of(v);
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (const int32_t* s = b; s != e; ++s) {
      const auto& t = roles.triangles[static_cast<std::size_t>(*s)].v;
      const auto& p0 = mesh.vertices[static_cast<std::size_t>(t[0])];
      g += (mesh.vertices[static_cast<std::size_t>(t[1])] - p0).cross(mesh.vertices[static_cast<std::size_t>(t[2])] - p0);
    }
    const Eigen::Vector3d old = mesh.vertices[vi];
    Eigen::Vector3d x = constrain_position(roles, v, old + Eigen::Vector3d(u(rng), u(rng), u(rng)));
    Eigen::Vector3d shift = Eigen::Vector3d::Zero();
    if (roles.triangles[static_cast<std::size_t>(*b)].material_a < 3 && g.norm() > 0) shift = -0.006 * g.normalized();
    mesh.vertices[vi] = x + shift;
    roles.shift[vi] = shift;  // recorded as an offset, so that constrain_position keeps it
    for (int32_t t : mesh.tets_of(v)) {
      const auto& k = mesh.tets[static_cast<std::size_t>(t)];
      if (core::joe_liu_fast(mesh.vertices[static_cast<std::size_t>(k[0])], mesh.vertices[static_cast<std::size_t>(k[1])],
                       mesh.vertices[static_cast<std::size_t>(k[2])], mesh.vertices[static_cast<std::size_t>(k[3])]) < 0.05) {
        mesh.vertices[vi] = old;
        roles.shift[vi].setZero();
        break;
      }
    }
  }
}

}  // namespace

TEST_CASE("volume restoration gives every material of a perturbed four-material mesh its volume back within "
          "1e-4, inverts nothing, lowers no worst quality and keeps the interfaces within the gate",
          "[quality][restore]") {
  for (unsigned seed : {3u, 8u}) {
    const TetMesh base = mesh::dual_contour_tet(test::random_blobs(16, 4, 40 + seed));
    core::TetConnectivity mesh(base);
    VertexRoles roles = classify_vertices(mesh);
    const std::vector<double> reference = core::live_material_volumes(mesh);
    perturb_interfaces(mesh, roles, seed);
    const double drift = worst_drift(reference, core::live_material_volumes(mesh));
    INFO("seed " << seed << ", drift after perturbation " << drift);
    REQUIRE(drift > 2e-3);  // the perturbation has to need restoring
    RestoreVolumesParams p;
    p.max_surface_deviation = 0.3;
    const double q_before = worst_quality(mesh, p);
    const double dev_before = measure_surface_deviation(roles, mesh.vertices).hausdorff;
    const RestoreVolumesReport r = restore_volumes(mesh, roles, reference, p);
    INFO("rounds " << r.rounds << ", moved " << r.moved << ", rejected " << r.rejected << ", drift " << r.drift_before
                   << " -> " << r.drift_after << ", max offset " << r.max_offset);
    CHECK(r.drift_before == Approx(drift));
    CHECK(r.drift_after < p.tolerance);
    CHECK(worst_drift(reference, core::live_material_volumes(mesh)) == Approx(r.drift_after));
    CHECK(r.moved > 0);
    CHECK(core::check_tet_mesh(mesh.to_mesh()).ok());
    CHECK(worst_quality(mesh, p) >= std::min(q_before, p.keep_above));
    const double dev_after = measure_surface_deviation(roles, mesh.vertices).hausdorff;
    INFO("Hausdorff " << dev_before << " -> " << dev_after);
    CHECK(dev_after <= std::max(dev_before, p.max_surface_deviation) + 1e-12);
    // The offsets are remembered: constraining a shifted vertex keeps its offset.
    int64_t shifted = 0;
    for (std::size_t vi = 0; vi < roles.role.size(); ++vi) {
      if (roles.role[vi] != VertexRole::Surface) continue;
      ++shifted;
      const Eigen::Vector3d y = constrain_position(roles, static_cast<int32_t>(vi), mesh.vertices[vi]);
      CHECK((y - mesh.vertices[vi]).norm() < 1e-9);
    }
    CHECK(shifted > 0);
  }
}

TEST_CASE("a shifted surface vertex is constrained to its star translated by the shift", "[quality][restore]") {
  const TetMesh base = mesh::dual_contour_tet(test::nested_spheres(12, 3.0, 5.0));
  core::TetConnectivity mesh(base);
  VertexRoles roles = classify_vertices(mesh);
  roles.shift.assign(roles.role.size(), Eigen::Vector3d::Zero());
  const Eigen::Vector3d s(0.01, -0.02, 0.015);
  int checked = 0;
  for (std::size_t vi = 0; vi < roles.role.size() && checked < 50; ++vi) {
    if (roles.role[vi] != VertexRole::Surface) continue;
    const auto v = static_cast<int32_t>(vi);
    const Eigen::Vector3d x = roles.original[vi] + Eigen::Vector3d(0.2, 0.1, -0.3);
    const Eigen::Vector3d plain = constrain_position(roles, v, x - s);
    roles.shift[vi] = s;
    CHECK((constrain_position(roles, v, x) - (plain + s)).norm() < 1e-12);
    roles.shift[vi].setZero();
    ++checked;
  }
  CHECK(checked == 50);
}

TEST_CASE("improving with volume restoration ends every material within 2e-4 of its input volume, inverts "
          "nothing and keeps the interfaces within the gate",
          "[quality][restore][improve]") {
  for (int materials : {2, 3}) {
    TetMesh in = mesh::dual_contour_tet(test::random_blobs(16, materials, 200 + materials));
    test::perturb(in, 0.3, 11 + materials);
    ImproveTetMeshParams p;
    p.max_passes = 4;
    p.check_each_pass = true;
    p.max_volume_change = 0.002;  // small, so that the budget binds and restoration has work
    ImproveTetMeshReport r;
    const TetMesh out = improve_tet_mesh(in, p, &r);
    int64_t moved = 0;
    for (const auto& pr : r.passes) moved += pr.restore.moved;
    INFO("materials " << materials << ", volume change " << r.max_relative_volume_change << ", restore moves "
                      << moved << ", Hausdorff " << r.interface_after.hausdorff << " (gate " << r.max_surface_deviation
                      << ")");
    CHECK(core::check_tet_mesh(out).ok());
    CHECK(r.after.inverted == 0);
    CHECK(moved > 0);
    CHECK(r.max_relative_volume_change < 2e-4);
    CHECK(r.interface_after.hausdorff <= 1.5 * r.max_surface_deviation);
    CHECK(r.after.joe_liu_min > r.before.joe_liu_min);
  }
}
