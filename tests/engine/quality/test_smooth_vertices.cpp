// Optimisation-based smoothing of ε = Σ max(1/Q − q, 0)^p, with interface vertices kept on their surface.
#include <catch2/catch.hpp>

#include <random>
#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/quality/smooth_vertices.h>
#include <hewmesh/quality/surface_deviation.h>
#include <hewmesh/quality/vertex_roles.h>

#include <hewmesh/core/tet_quality.h>

#include <random>

#include "improve_meshes.h"

using namespace hewmesh;
using namespace hewmesh::quality;

TEST_CASE("the smoothing energy's gradient matches central differences", "[quality][smooth]") {
  TetMesh m = mesh::dual_contour_tet(test::nested_spheres(10, 2.5, 4.0));
  test::perturb(m, 0.3, 7);
  core::TetConnectivity c(m);
  int checked = 0;
  for (int32_t v = 0; v < static_cast<int32_t>(m.vertices.size()) && checked < 30; v += 7) {
    for (double p : {2.0, 3.0}) {
      Eigen::Vector3d g;
      const Eigen::Vector3d x = m.vertices[static_cast<std::size_t>(v)];
      const double e = smoothing_energy(c, v, x, 1.0, p, &g);
      if (!(e > 1e-6)) continue;
      const double h = 1e-6;
      for (int i = 0; i < 3; ++i) {
        Eigen::Vector3d dx = Eigen::Vector3d::Zero();
        dx[i] = h;
        const double fd = (smoothing_energy(c, v, x + dx, 1.0, p) - smoothing_energy(c, v, x - dx, 1.0, p)) / (2 * h);
        CHECK(g[i] == Approx(fd).epsilon(1e-4).margin(1e-6 * std::abs(e)));
      }
      ++checked;
    }
  }
  CHECK(checked > 10);
}

TEST_CASE("smoothing a perturbed sphere mesh raises the worst quality and keeps interface vertices on their surface",
          "[quality][smooth]") {
  TetMesh m = mesh::dual_contour_tet(test::nested_spheres(14, 3.5, 5.5));
  test::perturb(m, 0.3, 3);
  core::TetConnectivity c(m);
  const VertexRoles roles = classify_vertices(c);
  CHECK(roles.counts[0] > 0);
  CHECK(roles.counts[1] > 0);
  const double before = core::measure_tet_quality(m).joe_liu_min;
  SmoothVerticesParams p;
  p.max_surface_deviation = 0.15;
  SmoothPassCounts counts;
  for (int pass = 0; pass < 3; ++pass) {
    const auto k = smooth_vertices(c, roles, p);
    counts.attempts += k.attempts;
    counts.successes += k.successes;
  }
  CHECK(counts.successes > 0);
  CHECK(counts.successes <= counts.attempts);
  const TetMesh out = c.to_mesh();
  const auto q = core::measure_tet_quality(out);
  CHECK(q.inverted == 0);
  CHECK(q.joe_liu_min > before);
  CHECK(out.tets == m.tets);  // smoothing never changes connectivity
  CHECK(core::check_tet_mesh(out).ok());
  int moved_surface = 0;
  for (std::size_t v = 0; v < out.vertices.size(); ++v) {
    const Eigen::Vector3d& x = out.vertices[v];
    switch (roles.role[v]) {
      case VertexRole::Corner:
        CHECK(x == m.vertices[v]);
        break;
      case VertexRole::Surface:
      case VertexRole::Curve:
        // On its original star / curve: constraining it again does not move it.
        CHECK((constrain_position(roles, static_cast<int32_t>(v), x) - x).norm() < 1e-9);
        if (x != m.vertices[v]) ++moved_surface;
        break;
      case VertexRole::Interior:
        break;
    }
  }
  CHECK(moved_surface > 0);
  CHECK(measure_surface_deviation(roles, out.vertices).hausdorff <= 1.5 * 0.15);
}

TEST_CASE("vertices where three materials meet are curve or corner vertices and corners never move",
          "[quality][smooth]") {
  TetMesh m = mesh::dual_contour_tet(test::random_blobs(14, 3, 11));
  core::TetConnectivity c(m);
  const VertexRoles roles = classify_vertices(c);
  CHECK(roles.counts[2] > 0);
  CHECK(roles.counts[3] > 0);
  // A vertex on tets of three or more materials (or two materials and the boundary) is never Interior/Surface.
  std::vector<std::set<int>> mats(m.vertices.size());
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (int32_t v : m.tets[t]) mats[static_cast<std::size_t>(v)].insert(m.materials[t]);
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if (mats[v].size() >= 3) CHECK((roles.role[v] == VertexRole::Curve || roles.role[v] == VertexRole::Corner));
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if (roles.role[v] == VertexRole::Corner) {
      CHECK(smooth_vertex(c, roles, static_cast<int32_t>(v), {}) == core::OpOutcome::NotApplicable);
    }
}

TEST_CASE("the smoothing quality is Joe–Liu, capped by the biased dihedral sine: 20° and 150° score alike",
          "[quality][smooth]") {
  SmoothVerticesParams p;
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0.5, std::sqrt(3.0) / 2, 0), d(0.5, std::sqrt(3.0) / 6, std::sqrt(2.0 / 3));
  // Regular: Joe–Liu 1, every dihedral angle acos(1/3) (sine 0.943), so the sine term decides.
  CHECK(smoothing_quality(a, b, c, d, p) == Approx(p.dihedral_weight * std::sqrt(8.0 / 9.0)).epsilon(1e-9));
  // Flat and needle-like tets: the value is min(Joe–Liu, w · min over angles of sin θ, or bias · sin θ if θ > 90°).
  for (const Eigen::Vector3d& e : {Eigen::Vector3d(0.5, std::sqrt(3.0) / 6, 0.05), Eigen::Vector3d(0.9, 0.1, 0.2),
                                   Eigen::Vector3d(0.5, 0.3, 3.0)}) {
    double s = 1;
    for (double angle : core::dihedral_angles(a, b, c, e)) {
      const double sn = std::sin(angle * 3.14159265358979323846 / 180);
      s = std::min(s, angle > 90 ? p.obtuse_bias * sn : sn);
    }
    CHECK(smoothing_quality(a, b, c, e, p) == Approx(std::min(core::joe_liu(a, b, c, e), p.dihedral_weight * s)).epsilon(1e-9));
  }
  const Eigen::Vector3d e(0.5, std::sqrt(3.0) / 6, 0.05);
  // A tet whose worst angles are exactly 20° and 150° would score 0.3 on the sine term.
  CHECK(p.dihedral_weight * std::sin(20 * 3.14159265358979323846 / 180) == Approx(0.3));
  CHECK(p.dihedral_weight * p.obtuse_bias * std::sin(150 * 3.14159265358979323846 / 180) == Approx(0.3));
  p.dihedral_weight = 0;
  CHECK(smoothing_quality(a, b, c, e, p) == Approx(core::joe_liu(a, b, c, e)));
}

TEST_CASE("the smoothing quality's gradient in one vertex matches central differences away from its kinks",
          "[quality][smooth]") {
  SmoothVerticesParams p;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  int compared = 0, sine_active = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Eigen::Vector3d x(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng)), c(u(rng), u(rng), u(rng)),
        d(u(rng), u(rng), u(rng));
    if (!(core::signed_volume(x, b, c, d) > 1e-3)) continue;
    Eigen::Vector3d g;
    const double q = smoothing_quality_gradient(x, b, c, d, p, g);
    REQUIRE(q == Approx(smoothing_quality(x, b, c, d, p)).epsilon(1e-9));
    // Central differences at two step sizes; skipped where they disagree (a kink of the min within reach).
    Eigen::Vector3d fd1, fd2;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d dx = Eigen::Vector3d::Zero();
      dx[k] = 1e-6;
      fd1[k] = (smoothing_quality(x + dx, b, c, d, p) - smoothing_quality(x - dx, b, c, d, p)) / 2e-6;
      fd2[k] = (smoothing_quality(x + 2 * dx, b, c, d, p) - smoothing_quality(x - 2 * dx, b, c, d, p)) / 4e-6;
    }
    if ((fd1 - fd2).norm() > 1e-6 * (1 + fd1.norm())) continue;
    ++compared;
    if (q < core::joe_liu(x, b, c, d) - 1e-9) ++sine_active;
    CHECK((g - fd1).norm() <= 1e-5 * (1 + fd1.norm()));
  }
  CHECK(compared > 100);
  CHECK(sine_active > 20);  // both pieces of the min were exercised
}

TEST_CASE("each applied vertex move, with and without the max-min phase, raises or keeps the worst quality "
          "around the vertex, and the mesh's worst rises",
          "[quality][smooth]") {
  TetMesh m = mesh::dual_contour_tet(test::nested_spheres(14, 3.5, 5.5));
  test::perturb(m, 0.35, 11);
  const SmoothVerticesParams defaults;
  const auto worst_around = [&](const core::TetConnectivity& c, int32_t v) {
    double q = 1;
    for (int32_t t : c.tets_of(v)) {
      const auto& k = c.tets[static_cast<std::size_t>(t)];
      q = std::min(q, smoothing_quality(c.vertices[static_cast<std::size_t>(k[0])], c.vertices[static_cast<std::size_t>(k[1])],
                                        c.vertices[static_cast<std::size_t>(k[2])], c.vertices[static_cast<std::size_t>(k[3])],
                                        defaults));
    }
    return q;
  };
  double initial_min = 1;
  {
    const core::TetConnectivity c(m);
    for (int32_t v = 0; v < static_cast<int32_t>(c.vertices.size()); ++v) initial_min = std::min(initial_min, worst_around(c, v));
  }
  double final_min[2] = {0, 0};
  for (int maxmin : {0, 1}) {
    core::TetConnectivity c(m);
    const VertexRoles roles = classify_vertices(c);
    SmoothVerticesParams p;
    p.max_surface_deviation = 0.15;
    p.max_min_iterations = maxmin ? 8 : 0;
    int applied = 0, lowered = 0;
    for (int pass = 0; pass < 3; ++pass)
      for (int32_t v = 0; v < static_cast<int32_t>(c.vertices.size()); ++v) {
        const double before = worst_around(c, v);
        if (before >= 0.5) continue;
        if (smooth_vertex(c, roles, v, p) != core::OpOutcome::Applied) continue;
        ++applied;
        if (worst_around(c, v) < before - 1e-12) ++lowered;
      }
    INFO("max-min " << maxmin);
    CHECK(applied > 0);
    CHECK(lowered == 0);
    const auto q = core::measure_tet_quality(c.to_mesh());
    CHECK(q.inverted == 0);
    final_min[maxmin] = 1;
    for (int32_t v = 0; v < static_cast<int32_t>(c.vertices.size()); ++v) final_min[maxmin] = std::min(final_min[maxmin], worst_around(c, v));
  }
  CHECK(final_min[0] > initial_min);
  CHECK(final_min[1] > initial_min);
}

TEST_CASE("change stamps: a smoothing pass with `tried` revisits only vertices whose neighbourhood changed",
          "[quality][smooth]") {
  TetMesh m = mesh::dual_contour_tet(test::nested_spheres(10, 2.5, 4.0));
  test::perturb(m, 0.3, 5);
  core::TetConnectivity c(m);
  const VertexRoles roles = classify_vertices(c);
  SmoothVerticesParams p;
  p.max_surface_deviation = 0.15;
  std::vector<uint64_t> tried;
  const auto first = smooth_vertices(c, roles, p, nullptr, &tried);
  REQUIRE(first.attempts > 0);
  // Repeat until nothing moves: then a further pass attempts nothing, since no stamp is newer than its try.
  // (The max-min phase now also runs for vertices whose worst tet is bad by its dihedral angles, not only
  // by Joe–Liu, so the last few vertices settle after more passes: 2 still moved after 50, none by 100.)
  SmoothPassCounts k = first;
  for (int pass = 0; pass < 100 && k.successes > 0; ++pass) k = smooth_vertices(c, roles, p, nullptr, &tried);
  REQUIRE(k.successes == 0);
  CHECK(smooth_vertices(c, roles, p, nullptr, &tried).attempts == 0);
  // A vertex move stamps the vertices of the tets around it (only those) past the clock of their last try.
  const int32_t v = c.tets[0][0];
  const uint64_t before = c.clock();
  c.moved(v);
  CHECK(c.clock() > before);
  for (int32_t t : c.tets_of(v))
    for (int32_t w : c.tets[static_cast<std::size_t>(t)]) CHECK(c.stamp(w) > tried[static_cast<std::size_t>(w)]);
  int64_t newer = 0;
  for (int32_t w = 0; w < static_cast<int32_t>(c.vertices.size()); ++w) newer += c.stamp(w) > before;
  CHECK(newer < static_cast<int64_t>(c.vertices.size()));
  // With stamping off (a trial that may be undone) nothing is stamped.
  c.stamping = false;
  const uint64_t now = c.clock();
  c.moved(v);
  c.stamp_tets({0});
  CHECK(c.clock() == now);
}

TEST_CASE("smoothing in rounds of independent vertices gives the same mesh on one thread and on many, keeps "
          "the volume budget and interfaces, and raises the worst quality",
          "[quality][smooth]") {
  TetMesh m = mesh::dual_contour_tet(test::random_blobs(14, 3, 4));
  test::perturb(m, 0.35, 9);
  const double before = core::measure_tet_quality(m).joe_liu_min;
  std::vector<Eigen::Vector3d> result[2];
  for (int par : {0, 1}) {
    core::TetConnectivity c(m);
    const VertexRoles roles = classify_vertices(c);
    SmoothVerticesParams p;
    p.max_surface_deviation = 0.15;
    p.rounds = true;
    p.parallel = par == 1;
    VolumeBudget budget = make_volume_budget(c, 0.002);
    std::vector<uint64_t> tried;
    SmoothPassCounts k;
    for (int pass = 0; pass < 4; ++pass) {
      const auto r = smooth_vertices(c, roles, p, &budget, &tried);
      k.attempts += r.attempts;
      k.successes += r.successes;
    }
    INFO("parallel " << par);
    CHECK(k.successes > 0);
    for (std::size_t mat = 0; mat < budget.reference.size(); ++mat)
      if (budget.reference[mat] > 0) CHECK(std::abs(budget.change[mat]) <= 0.002 * budget.reference[mat] * (1 + 1e-9));
    const TetMesh out = c.to_mesh();
    const auto q = core::measure_tet_quality(out);
    CHECK(q.inverted == 0);
    CHECK(q.joe_liu_min > before);
    CHECK(measure_surface_deviation(roles, out.vertices).hausdorff <= 1.5 * 0.15);
    CHECK(core::check_tet_mesh(out).ok());
    result[par] = out.vertices;
  }
  REQUIRE(result[0].size() == result[1].size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < result[0].size(); ++i) differ += result[0][i] != result[1][i];
  CHECK(differ == 0);
}

// An edge split's trial vertex is smoothed off the mesh (smooth_new_vertex); it must land exactly where
// smooth_vertex puts it once the split is made in the mesh, round after round.
TEST_CASE("smoothing a new vertex off the mesh moves it exactly as smoothing it in the mesh", "[quality][smooth]") {
  TetMesh m = mesh::dual_contour_tet(test::nested_spheres(12, 3.0, 5.0));
  test::perturb(m, 0.35, 17);
  const core::TetConnectivity start(m);
  const VertexRoles roles0 = classify_vertices(start);
  SmoothVerticesParams p;
  int compared = 0, moved = 0;
  for (std::size_t t = 0; t < start.tets.size() && compared < 60; t += 7) {
    const auto& k = start.tets[t];
    const int32_t a = k[0], b = k[1];
    // Both ends interior: the ring around ab is closed and of one material.
    if (roles0.role[static_cast<std::size_t>(a)] != VertexRole::Interior ||
        roles0.role[static_cast<std::size_t>(b)] != VertexRole::Interior)
      continue;
    const std::vector<int32_t> ring = start.edge_tets(a, b);
    const auto m_index = static_cast<int32_t>(start.vertices.size());
    std::vector<std::array<int32_t, 4>> halves;
    for (int32_t r : ring)
      for (int32_t replaced : {a, b}) {
        auto half = start.tets[static_cast<std::size_t>(r)];
        for (auto& w : half)
          if (w == replaced) w = m_index;
        halves.push_back(half);
      }
    const Eigen::Vector3d mid =
        0.5 * (start.vertices[static_cast<std::size_t>(a)] + start.vertices[static_cast<std::size_t>(b)]);
    core::TetConnectivity in = start;
    VertexRoles roles_in = roles0, roles_off = roles0;
    REQUIRE(in.add_vertex(mid) == m_index);
    add_interior_vertex(roles_in, mid);
    add_interior_vertex(roles_off, mid);
    in.replace(ring, halves, start.materials[static_cast<std::size_t>(ring[0])]);
    Eigen::Vector3d x = mid;
    for (int round = 0; round < 3; ++round) {
      const core::OpOutcome o_in = smooth_vertex(in, roles_in, m_index, p);
      const core::OpOutcome o_off = smooth_new_vertex(start, roles_off, m_index, halves, x, p);
      INFO("tet " << t << " round " << round);
      REQUIRE(o_in == o_off);
      CHECK(in.vertices[static_cast<std::size_t>(m_index)] == x);  // bit for bit
      if (o_in != core::OpOutcome::Applied) break;
      ++moved;
    }
    ++compared;
  }
  CHECK(compared >= 20);
  CHECK(moved > 0);
}
