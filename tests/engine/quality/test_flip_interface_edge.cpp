// Interface edge flips (flip_interface_edge.h) and the combined quality that schedules the improver.
#include <catch2/catch.hpp>
#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/quality/flip_interface_edge.h>
#include <hewmesh/quality/improve_tet_mesh.h>
#include <hewmesh/quality/surface_deviation.h>
#include <hewmesh/core/tet_quality.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "improve_meshes.h"

using namespace hewmesh;
using namespace hewmesh::quality;

namespace {

std::map<uint16_t, double> volumes(const TetMesh& m) {
  std::map<uint16_t, double> v;
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    const auto& k = m.tets[t];
    v[m.materials[t]] += core::signed_volume(m.vertices[static_cast<std::size_t>(k[0])], m.vertices[static_cast<std::size_t>(k[1])],
                                       m.vertices[static_cast<std::size_t>(k[2])], m.vertices[static_cast<std::size_t>(k[3])]);
  }
  return v;
}

std::map<std::pair<int, int>, std::size_t> faces_per_pair(const TetMesh& m) {
  std::map<std::pair<int, int>, std::size_t> n;
  for (const auto& f : test::interface_faces(m)) n[{std::get<3>(f), std::get<4>(f)}]++;
  return n;
}

}  // namespace

TEST_CASE("interface edge flips never lower the worst quality they touch and keep the mesh, volumes and interfaces "
          "within their gates",
          "[quality][improve][iflip]") {
  TetMesh in = mesh::dual_contour_tet(test::nested_spheres(16, 4.0, 6.5));
  test::perturb(in, 0.3, 11);
  core::TetConnectivity mesh(in);
  VertexRoles roles = classify_vertices(mesh);
  const double fraction = 0.005, gate = 0.3;
  VolumeBudget budget = make_volume_budget(mesh, fraction);
  FlipInterfaceEdgeParams params;
  int applied = 0, planned = 0;
  std::set<std::array<int32_t, 3>> exposed;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    if (!mesh.alive(static_cast<int32_t>(t))) continue;
    const auto k = mesh.tets[t];
    for (const auto& e : kTetEdges) {
      const int32_t a = k[static_cast<std::size_t>(e[0])], b = k[static_cast<std::size_t>(e[1])];
      InterfaceFlipPlan plan;
      if (plan_interface_flip(mesh, roles, a, b, params, plan) != core::OpOutcome::Applied) continue;
      ++planned;
      std::vector<int32_t> ids;
      if (apply_interface_flip(mesh, roles, plan, gate, &budget, &ids) != core::OpOutcome::Applied) continue;
      ++applied;
      double worst = 1e300;
      for (int32_t n : ids) worst = std::min(worst, mesh.quality(n));
      CHECK(worst > plan.old_min);
      CHECK(!mesh.has_edge(a, b));
      CHECK(mesh.has_edge(plan.u, plan.w));
      std::array<int32_t, 3> f1{plan.u, plan.w, plan.a}, f2{plan.u, plan.w, plan.b};
      std::sort(f1.begin(), f1.end());
      std::sort(f2.begin(), f2.end());
      exposed.insert(f1);
      exposed.insert(f2);
      break;  // this tet slot may now hold a new tet
    }
  }
  INFO("planned " << planned << ", applied " << applied);
  REQUIRE(applied > 0);
  const TetMesh out = mesh.to_mesh();
  const auto check = core::check_tet_mesh(out);
  INFO(check.summary());
  CHECK(check.ok());
  // A flip swaps two interface faces of one pair for two of the same pair.
  CHECK(faces_per_pair(out) == faces_per_pair(in));
  // The faces the flips exposed are interface faces of the output (unless a later flip took them away,
  // which exposed_face forbids: an exposed face is never flipped again).
  std::set<std::array<int32_t, 3>> out_faces;
  for (const auto& f : test::interface_faces(out)) out_faces.insert({std::get<0>(f), std::get<1>(f), std::get<2>(f)});
  for (const auto& f : exposed) CHECK(out_faces.count(f) == 1);
  const auto v0 = volumes(in), v1 = volumes(out);
  for (const auto& [m, v] : v0) CHECK(std::abs(v1.at(m) - v) <= fraction * v * (1 + 1e-9));
  CHECK(measure_surface_deviation(roles, out.vertices).hausdorff <= gate * (1 + 1e-9));
}

TEST_CASE("an interface flip that cannot raise the worst quality by min_gain, or whose hinge is bent, is refused "
          "and changes nothing",
          "[quality][improve][iflip]") {
  TetMesh in = mesh::dual_contour_tet(test::nested_spheres(14, 3.5, 5.5));
  test::perturb(in, 0.3, 3);
  core::TetConnectivity mesh(in);
  VertexRoles roles = classify_vertices(mesh);
  VolumeBudget budget = make_volume_budget(mesh, 0.005);
  for (int variant = 0; variant < 2; ++variant) {
    FlipInterfaceEdgeParams params;
    if (variant == 0) params.min_gain = 2;     // no tet quality exceeds 1
    else params.min_hinge = 180.0 + 1e-9;      // no hinge is flatter than flat
    int failed = 0;
    for (std::size_t t = 0; t < mesh.tets.size(); ++t)
      for (const auto& e : kTetEdges) {
        const core::OpOutcome o = flip_interface_edge(mesh, roles, mesh.tets[t][static_cast<std::size_t>(e[0])],
                                                mesh.tets[t][static_cast<std::size_t>(e[1])], params, 1.0, &budget);
        CHECK(o != core::OpOutcome::Applied);
        failed += o == core::OpOutcome::Failed;
      }
    INFO("variant " << variant);
    CHECK(failed > 0);  // there were interface edges to refuse
  }
  const TetMesh out = mesh.to_mesh();
  CHECK(out.tets == in.tets);
  CHECK(out.materials == in.materials);
  CHECK(roles.caps.empty());
}

TEST_CASE("the combined quality is Joe-Liu at weight 0, never above Joe-Liu, and puts Joe-Liu 0.3 at 20 and 150 degrees",
          "[quality][improve]") {
  const SmoothVerticesParams sp;
  // A regular tet: Joe–Liu 1, dihedral 70.53°.
  const Eigen::Vector3d a(1, 1, 1), b(1, -1, -1), c(-1, 1, -1), d(-1, -1, 1);
  const Eigen::Vector3d* p[4] = {&a, &b, &c, &d};
  if (core::signed_volume(a, b, c, d) < 0) std::swap(p[2], p[3]);
  CHECK(core::combined_quality(*p[0], *p[1], *p[2], *p[3], 0, 1) == Approx(core::joe_liu(*p[0], *p[1], *p[2], *p[3])));
  CHECK(core::combined_quality(*p[0], *p[1], *p[2], *p[3], sp.dihedral_weight, sp.obtuse_bias) ==
        Approx(std::min(1.0, sp.dihedral_weight * std::sin(std::acos(1.0 / 3)))));
  // Random tets: the combined quality never exceeds Joe–Liu, and the dihedral part is w · sin(min angle)
  // or w · bias · sin(max angle).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 500; ++i) {
    Eigen::Vector3d q[4];
    for (auto& x : q) x = Eigen::Vector3d(u(rng), u(rng), u(rng));
    if (core::signed_volume(q[0], q[1], q[2], q[3]) <= 0) std::swap(q[2], q[3]);
    const double jl = core::joe_liu(q[0], q[1], q[2], q[3]);
    const double cq = core::combined_quality(q[0], q[1], q[2], q[3], sp.dihedral_weight, sp.obtuse_bias);
    CHECK(cq <= jl + 1e-12);
    const auto angles = core::dihedral_angles(q[0], q[1], q[2], q[3]);
    double s = 1;
    for (double t : angles) s = std::min(s, (t > 90 ? sp.obtuse_bias : 1.0) * std::sin(t * M_PI / 180));
    CHECK(cq == Approx(std::min(jl, sp.dihedral_weight * s)).margin(1e-9));
  }
  CHECK(sp.dihedral_weight * std::sin(20 * M_PI / 180) == Approx(0.3));
  CHECK(sp.dihedral_weight * sp.obtuse_bias * std::sin(150 * M_PI / 180) == Approx(0.3));
}

TEST_CASE("improvement with interface flips and the dihedral schedule keeps the mesh valid, the interfaces' faces "
          "per material pair, the volumes and the deviation gate",
          "[quality][improve][iflip]") {
  TetMesh in = mesh::dual_contour_tet(test::nested_spheres(16, 4.0, 6.5));
  test::perturb(in, 0.35, 17);
  for (int schedule : {0, 1, 2}) {
    ImproveTetMeshParams p;
    p.check_each_pass = true;
    p.interface_flips = true;
    p.dihedral_schedule = schedule;
    p.max_passes = 4;
    ImproveTetMeshReport r;
    const TetMesh out = improve_tet_mesh(in, p, &r);
    INFO("schedule " << schedule << ": " << r.after.dihedral_min << ".." << r.after.dihedral_max << " JL "
                     << r.after.joe_liu_min << ", interface flips " << r.interface_flip.successes << "/"
                     << r.interface_flip.attempts);
    CHECK(core::check_tet_mesh(out).ok());
    CHECK(r.after.inverted == 0);
    CHECK(r.after.joe_liu_min > r.before.joe_liu_min);
    CHECK(r.interface_flip.successes <= r.interface_flip.attempts);
    CHECK(r.interface_flip.attempts > 0);
    // Flips swap interface faces two for two; cap removals (boundary) take two and expose two.
    CHECK(faces_per_pair(out) == faces_per_pair(in));
    CHECK(r.max_relative_volume_change <= p.max_volume_change + 1e-9);
    CHECK(r.interface_after.hausdorff <= 1.5 * r.max_surface_deviation);
  }
}
