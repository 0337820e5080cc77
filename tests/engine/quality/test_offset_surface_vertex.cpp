// Surface vertex offsets along the interface normal (offset_surface_vertex.h).
#include <catch2/catch.hpp>
#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/quality/offset_surface_vertex.h>
#include <hewmesh/quality/surface_deviation.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "improve_meshes.h"

using namespace hewmesh;
using namespace hewmesh::quality;

namespace {

double worst_around(const core::TetConnectivity& mesh, int32_t v, const SmoothVerticesParams& q) {
  double w = std::numeric_limits<double>::infinity();
  for (int32_t t : mesh.tets_of(v)) {
    const auto& k = mesh.tets[static_cast<std::size_t>(t)];
    w = std::min(w, smoothing_quality(mesh.vertices[static_cast<std::size_t>(k[0])], mesh.vertices[static_cast<std::size_t>(k[1])],
                                      mesh.vertices[static_cast<std::size_t>(k[2])], mesh.vertices[static_cast<std::size_t>(k[3])], q));
  }
  return w;
}

}  // namespace

TEST_CASE("a surface or curve vertex offset raises the worst quality around it, inverts nothing, keeps its star within "
          "the gate and the volume budget, and is remembered as a shift",
          "[quality][offset]") {
  TetMesh in = mesh::dual_contour_tet(test::random_blobs(14, 3, 91));
  test::perturb(in, 0.35, 17);
  core::TetConnectivity mesh(in);
  VertexRoles roles = classify_vertices(mesh);
  OffsetSurfaceVertexParams p;
  p.max_surface_deviation = 0.3;
  p.curves = true;
  VolumeBudget budget = make_volume_budget(mesh, 0.002);
  int64_t applied = 0, failed = 0, not_applicable = 0, curve = 0;
  for (std::size_t vi = 0; vi < roles.role.size(); ++vi) {
    const auto v = static_cast<int32_t>(vi);
    const double before = worst_around(mesh, v, p.quality);
    const Eigen::Vector3d x0 = mesh.vertices[vi];
    const core::OpOutcome o = offset_surface_vertex(mesh, roles, v, p, &budget);
    if (o != core::OpOutcome::Applied) {
      (o == core::OpOutcome::Failed ? failed : not_applicable)++;
      CHECK(mesh.vertices[vi] == x0);  // nothing changed
      continue;
    }
    ++applied;
    CHECK((roles.role[vi] == VertexRole::Surface || roles.role[vi] == VertexRole::Curve));
    if (roles.role[vi] == VertexRole::Curve) ++curve;
    CHECK(worst_around(mesh, v, p.quality) > before + p.min_gain);
    CHECK(fan_within(roles, mesh.vertices, v, mesh.vertices[vi], p.max_surface_deviation + 1e-12));
    CHECK((constrain_position(roles, v, mesh.vertices[vi]) - mesh.vertices[vi]).norm() < 1e-9);
    CHECK((mesh.vertices[vi] - x0).norm() <= p.max_surface_deviation + 1e-12);
  }
  INFO("applied " << applied << " (curve " << curve << "), failed " << failed << ", not applicable " << not_applicable);
  CHECK(applied > 0);
  CHECK(curve > 0);
  CHECK(failed > 0);
  CHECK(not_applicable > 0);  // interior and corner vertices
  CHECK(core::check_tet_mesh(mesh.to_mesh()).ok());
  for (std::size_t m = 0; m < budget.reference.size(); ++m)
    if (budget.reference[m] > 0) CHECK(std::abs(budget.change[m]) <= 0.002 * budget.reference[m] * (1 + 1e-9));
}
