// GHO smoothing of a dual-contoured tet mesh's interfaces (engine/flow/smooth_interfaces): the interior
// follows without inverting a tet, topology is unchanged and material volumes are kept.
#include <catch2/catch.hpp>
#include <hewmesh/flow/smooth_hex_interfaces.h>
#include <hewmesh/flow/smooth_interfaces.h>
#include <hewmesh/mesh/dual_contour_hex.h>
#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/mesh/dual_contour_tet.h>
#include <hewmesh/core/surface_intersections.h>
#include <hewmesh/core/tet_quality.h>

#include "flow_shapes.h"
#include "progress_recorder.h"

#include <algorithm>
#include <random>

using namespace hewmesh;

namespace {

TetMesh two_material_ball() {
  const test::Sphere s{Eigen::Vector3d(11.6, 11.3, 11.45), 9.0};
  LabelVolume v = test::voxelise(24, [&](const Eigen::Vector3d& p) { return s.inside(p); });
  for (int z = 0; z < 24; ++z)
    for (int y = 0; y < 24; ++y)
      for (int x = 0; x < 24; ++x)
        if (v.at(x, y, z) && (Eigen::Vector3d(x, y, z) - s.centre).norm() <= 5.0) v.at(x, y, z) = 2;
  return mesh::dual_contour_tet(v);
}

}  // namespace

TEST_CASE("tet interfaces after 100 GHO steps: no inverted tet, same topology, material volumes within 1%", "[flow]") {
  TetMesh m = two_material_ball();
  REQUIRE(core::check_tet_mesh(m).ok());
  const auto tets = m.tets;
  const flow::InterfaceSurface s = flow::extract_interfaces(m);
  std::size_t interface_faces = 0;
  for (const auto& pr : s.surface.materials) interface_faces += pr[1] != 0;
  CHECK(interface_faces > 0);
  flow::SmoothInterfacesParams p;
  p.flow.flow = flow::FlowKind::Gho;
  const flow::SmoothInterfacesReport r = flow::smooth_interfaces(m, p);
  INFO("volume change " << r.max_relative_volume_change() << ", surface rms displacement "
                        << r.surface.rms_displacement << ", interior moves " << r.interior_moves << " rejected "
                        << r.interior_rejected << ", pulled back " << r.pulled_back);
  CHECK(r.inverted == 0);
  CHECK(m.tets == tets);
  CHECK(core::check_tet_mesh(m).ok());
  REQUIRE(r.volume_after.size() == 2);
  CHECK(r.max_relative_volume_change() < 0.01);
  CHECK(r.surface.rms_displacement > 0.05);
  CHECK(r.interior_moves > 0);
}

TEST_CASE("extracted interface network of a tet mesh encloses each material's tet volume", "[flow]") {
  const TetMesh m = two_material_ball();
  const flow::InterfaceSurface s = flow::extract_interfaces(m);
  const auto surf = material_volumes(s.surface);
  const auto tet = core::tet_material_volume_map(m);
  REQUIRE(surf.size() == 2);
  for (const auto& [mat, v] : tet) CHECK(surf.at(mat) == Approx(v).epsilon(1e-9));
}

TEST_CASE("hex interfaces after 100 GHO steps (quads split in two): no inverted hex, volumes within 1%", "[flow]") {
  const test::Sphere s{Eigen::Vector3d(11.6, 11.3, 11.45), 9.0};
  LabelVolume v = test::voxelise(24, [&](const Eigen::Vector3d& p) { return s.inside(p); });
  for (int z = 0; z < 24; ++z)
    for (int y = 0; y < 24; ++y)
      for (int x = 0; x < 24; ++x)
        if (v.at(x, y, z) && (Eigen::Vector3d(x, y, z) - s.centre).norm() <= 5.0) v.at(x, y, z) = 2;
  HexMesh m = mesh::dual_contour_hex(v);
  const auto hexes = m.hexes;
  flow::SmoothHexInterfacesReport before;
  {
    flow::SmoothHexInterfacesParams none;
    none.flow.flow = flow::FlowKind::None;
    HexMesh copy = m;
    before = flow::smooth_hex_interfaces(copy, none);
  }
  REQUIRE(before.inverted == 0);
  flow::SmoothHexInterfacesParams p;
  const flow::SmoothHexInterfacesReport r = flow::smooth_hex_interfaces(m, p);
  INFO("volume change " << r.max_relative_volume_change() << ", surface rms displacement "
                        << r.surface.rms_displacement << ", interior moves " << r.interior_moves << " rejected "
                        << r.interior_rejected << ", pulled back " << r.pulled_back << ", inverted " << r.inverted);
  CHECK(r.inverted == 0);
  CHECK(m.hexes == hexes);
  REQUIRE(r.volume_after.size() == 2);
  CHECK(r.max_relative_volume_change() < 0.01);
  CHECK(r.surface.rms_displacement > 0.05);
}

namespace {

// n³ unit cubes, each cut into the 6 positive Kuhn tets around its 0–7 diagonal; material 1.
TetMesh kuhn_grid(int n) {
  TetMesh m;
  const int s = n + 1;
  auto id = [&](int x, int y, int z) { return int32_t(x + s * (y + s * z)); };
  for (int z = 0; z < s; ++z)
    for (int y = 0; y < s; ++y)
      for (int x = 0; x < s; ++x) m.vertices.emplace_back(x, y, z);
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
        for (const auto& p : perms) {
          int c[3] = {x, y, z};
          std::array<int32_t, 4> t{};
          t[0] = id(c[0], c[1], c[2]);
          for (int k = 0; k < 3; ++k) {
            ++c[p[k]];
            t[static_cast<std::size_t>(k) + 1] = id(c[0], c[1], c[2]);
          }
          if (flow::tet_volume(TetMesh{{m.vertices[static_cast<std::size_t>(t[0])], m.vertices[static_cast<std::size_t>(t[1])],
                                  m.vertices[static_cast<std::size_t>(t[2])], m.vertices[static_cast<std::size_t>(t[3])]},
                                 {{0, 1, 2, 3}},
                                 {1}},
                         0) < 0)
            std::swap(t[2], t[3]);
          m.tets.push_back(t);
          m.materials.push_back(1);
        }
  return m;
}

std::size_t inverted_tets(const TetMesh& m) {
  std::size_t n = 0;
  for (std::size_t t = 0; t < m.tets.size(); ++t) n += flow::tet_volume(m, t) <= 0;
  return n;
}

// Is some tet holding both a and b inverted with a at `pa` and b at `pb`?
bool shared_tet_inverted(TetMesh& m, int32_t a, int32_t b, const Eigen::Vector3d& pa, const Eigen::Vector3d& pb,
                         std::vector<std::size_t>* which) {
  const Eigen::Vector3d oa = m.vertices[static_cast<std::size_t>(a)], ob = m.vertices[static_cast<std::size_t>(b)];
  m.vertices[static_cast<std::size_t>(a)] = pa, m.vertices[static_cast<std::size_t>(b)] = pb;
  bool any = false;
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    const auto& q = m.tets[t];
    if (std::count(q.begin(), q.end(), a) && std::count(q.begin(), q.end(), b) && flow::tet_volume(m, t) <= 0) {
      any = true;
      if (which) which->push_back(t);
    }
  }
  m.vertices[static_cast<std::size_t>(a)] = oa, m.vertices[static_cast<std::size_t>(b)] = ob;
  return any;
}

}  // namespace

// The failure of the BrainWeb step-3 phantom (3 of 3.13 M tets left inverted): adjacent inverted tets
// where pulling any one vertex back cannot make all of its tets positive, because a tet it shares with
// another moved vertex stays inverted whatever this vertex does. Two surface vertices a, b on one edge:
// a's move alone inverts a tet T1 of the edge, b's alone another T2, and with both moved both stay
// inverted, so neither a nor b can be pulled back on its own (volume is linear in one vertex).
TEST_CASE("the post-flow repair leaves no inverted tet where two moved vertices block each other's pull-back", "[flow]") {
  const TetMesh grid = kuhn_grid(4);
  const int32_t a = 1 + 5 * (2 + 5 * 2), b = 2 + 5 * (2 + 5 * 2);  // (1,2,2) and (2,2,2): an interior edge
  TetMesh m = grid;
  const Eigen::Vector3d xa = grid.vertices[static_cast<std::size_t>(a)], xb = grid.vertices[static_cast<std::size_t>(b)];
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.9, 0.9);
  Eigen::Vector3d da, db;
  bool found = false;
  for (int trial = 0; trial < 200000 && !found; ++trial) {
    da = Eigen::Vector3d(u(rng), u(rng), u(rng)), db = Eigen::Vector3d(u(rng), u(rng), u(rng));
    std::vector<std::size_t> t1_a, t1_ab, t2_b, t2_ab;
    // T1: inverted with a moved (b home) and with both moved; T2 the same for b.
    if (!shared_tet_inverted(m, a, b, xa + da, xb, &t1_a) || !shared_tet_inverted(m, a, b, xa, xb + db, &t2_b)) continue;
    shared_tet_inverted(m, a, b, xa + da, xb + db, &t1_ab);
    auto both = [&](const std::vector<std::size_t>& x) {
      for (std::size_t t : x)
        if (std::count(t1_ab.begin(), t1_ab.end(), t)) return true;
      return false;
    };
    found = both(t1_a) && both(t2_b);
  }
  REQUIRE(found);
  m.vertices[static_cast<std::size_t>(a)] = xa + da;
  m.vertices[static_cast<std::size_t>(b)] = xb + db;
  REQUIRE(inverted_tets(m) > 0);
  const std::vector<uint8_t> on_surface(m.vertices.size(), 1);  // no interior relaxation: the repair alone
  flow::SmoothInterfacesParams p;
  flow::SmoothInterfacesReport r;
  flow::relax_interior(m, grid.vertices, on_surface, p, r);
  INFO("pulled back " << r.pulled_back << ", reverted " << r.reverted);
  CHECK(r.inverted == 0);
  CHECK(inverted_tets(m) == 0);
  CHECK(core::check_tet_mesh(m).ok());
  for (std::size_t i = 0; i < m.vertices.size(); ++i)
    if (int32_t(i) != a && int32_t(i) != b) CHECK(m.vertices[i] == grid.vertices[i]);
}

TEST_CASE("the post-flow repair leaves no inverted tet after large random moves of half the vertices", "[flow]") {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const TetMesh grid = kuhn_grid(6);
    TetMesh m = grid;
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-0.7, 0.7);
    std::vector<uint8_t> on_surface(m.vertices.size(), 0);
    for (std::size_t i = 0; i < m.vertices.size(); ++i)
      if (rng() % 2) on_surface[i] = 1, m.vertices[i] += Eigen::Vector3d(u(rng), u(rng), u(rng));
    const std::size_t before = inverted_tets(m);
    REQUIRE(before > 50);
    flow::SmoothInterfacesParams p;
    flow::SmoothInterfacesReport r;
    flow::relax_interior(m, grid.vertices, on_surface, p, r);
    INFO("seed " << seed << ": " << before << " inverted before, pulled back " << r.pulled_back << ", reverted "
                 << r.reverted << ", interior moves " << r.interior_moves);
    CHECK(r.inverted == 0);
    CHECK(inverted_tets(m) == 0);
    // The repair does not simply revert everything: most moved vertices keep some of their move.
    std::size_t kept = 0, moved = 0;
    for (std::size_t i = 0; i < m.vertices.size(); ++i)
      if (on_surface[i]) ++moved, kept += m.vertices[i] != grid.vertices[i];
    CHECK(kept > moved / 2);
  }
}

TEST_CASE("harmonic interior relaxation carries an affine move of the boundary exactly into the interior", "[flow]") {
  // On the Kuhn grid every interior vertex's edge star is centrally symmetric, so affine displacements
  // are discrete-harmonic: CG must reproduce them (to its tolerance), and no umbrella sweep runs.
  const TetMesh grid = kuhn_grid(6);
  TetMesh m = grid;
  Eigen::Matrix3d A;
  A << 0.08, 0.03, -0.02, 0.01, -0.05, 0.04, 0.02, 0.02, 0.06;
  const Eigen::Vector3d shift(0.3, -0.2, 0.1);
  std::vector<uint8_t> on_surface(m.vertices.size(), 0);
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const Eigen::Vector3d& x = grid.vertices[i];
    if (x.minCoeff() == 0 || x.maxCoeff() == 6) on_surface[i] = 1, m.vertices[i] = x + A * x + shift;
  }
  flow::SmoothInterfacesParams p;
  p.interior = flow::InteriorRelax::Harmonic;
  p.relax_sweeps = 0;
  p.harmonic_tolerance = 1e-12;
  flow::SmoothInterfacesReport r;
  flow::relax_interior(m, grid.vertices, on_surface, p, r);
  INFO("CG iterations " << r.harmonic_iterations << ", reverted " << r.harmonic_reverted);
  CHECK(r.harmonic_iterations > 0);
  CHECK(r.harmonic_reverted == 0);
  double worst = 0;
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const Eigen::Vector3d& x = grid.vertices[i];
    worst = std::max(worst, (m.vertices[i] - (x + A * x + shift)).norm());
  }
  CHECK(worst < 1e-8);
  CHECK(r.inverted == 0);
}

TEST_CASE("after 100 GHO steps ideal-apex sweeps leave the interfaces where the flow put them and 10% fewer tets outside 20..150 deg", "[flow]") {
  const TetMesh in = two_material_ball();
  flow::InterfaceSurface s = flow::extract_interfaces(in);
  flow::SmoothInterfacesParams base;
  flow::smooth_surface(s.surface, base.flow);
  // Tets with a dihedral angle below 20° or above 150°.
  auto bad_tets = [](const TetMesh& m) {
    std::size_t n = 0;
    for (const auto& t : m.tets) {
      const auto a = core::dihedral_angles(m.vertices[static_cast<std::size_t>(t[0])], m.vertices[static_cast<std::size_t>(t[1])],
                                              m.vertices[static_cast<std::size_t>(t[2])], m.vertices[static_cast<std::size_t>(t[3])]);
      n += *std::min_element(a.begin(), a.end()) < 20 || *std::max_element(a.begin(), a.end()) > 150;
    }
    return n;
  };
  std::size_t q[2] = {0, 0};
  for (int mode = 0; mode < 2; ++mode) {
    flow::SmoothInterfacesParams p = base;
    p.interior = flow::InteriorRelax::Centroid;
    p.gate_rounds = 0;  // the interfaces exactly where the flow put them
    p.quality_sweeps = mode ? 5 : 0;
    p.umbrella_target = flow::UmbrellaTarget::IdealApex;
    p.good_quality = 1;
    TetMesh m = in;
    const auto r = flow::smooth_interfaces_with(m, p, [&](SurfaceMesh& surf, const flow::GhoFlowParams&, const Progress&) {
      surf = s.surface;
      return flow::GhoFlowReport{};
    });
    CHECK(r.inverted == 0);
    CHECK(core::check_tet_mesh(m).ok());
    CHECK(r.max_relative_volume_change() < 1e-4);
    // The relaxation moves interior vertices only: a surface vertex is off the flow's position only where
    // the repair pulled it back (a few) or the volume restoration nudged it (by far less than 0.01 voxel).
    std::size_t off = 0;
    for (std::size_t i = 0; i < s.tet_vertex.size(); ++i)
      off += (m.vertices[static_cast<std::size_t>(s.tet_vertex[i])] - s.surface.vertices[i]).norm() > 0.01;
    INFO("mode " << mode << ": " << off << " of " << s.tet_vertex.size() << " surface vertices off the flow's positions");
    CHECK(off * 100 < s.tet_vertex.size());
    q[mode] = bad_tets(m);
  }
  INFO("tets outside 20..150 deg: centroid sweeps alone " << q[0] << ", with ideal-apex sweeps " << q[1]);
  CHECK(q[1] * 10 < q[0] * 9);
}

namespace {

// Two slabs of label 1 (x ∈ [2, 6] and [8, 12] in voxel centres) across a one-voxel gap of background
// (x = 7): the walls facing each other across the gap are boundary faces 1 voxel apart, no tet between.
TetMesh two_slabs_across_a_gap() {
  LabelVolume v = test::voxelise(15, [](const Eigen::Vector3d& p) {
    const bool slab = (p.x() >= 2 && p.x() <= 6) || (p.x() >= 8 && p.x() <= 12);
    return slab && p.y() >= 2 && p.y() <= 12 && p.z() >= 2 && p.z() <= 12;
  });
  return mesh::dual_contour_tet(v);
}

// A stand-in for a flow that bulges a gap wall: the left slab's right wall (x = 6.5) moves 1.2 voxels into
// the gap, through the right slab's wall at x = 7.5, tapering to 0 at its rim.
std::size_t push_wall(SurfaceMesh& surf) {
  std::size_t n = 0;
  for (auto& x : surf.vertices)
    if (std::abs(x.x() - 6.5) < 0.3 && x.y() > 2 && x.y() < 12 && x.z() > 2 && x.z() < 12) {
      const double rim = std::min({x.y() - 2, 12 - x.y(), x.z() - 2, 12 - x.z()});
      x.x() += 1.2 * std::min(1.0, rim / 2.0), ++n;
    }
  return n;
}

}  // namespace

TEST_CASE("a gap wall pushed through its neighbour: the repair leaves no intersecting surface faces, no inverted tet and the volumes",
          "[flow][intersections]") {
  const TetMesh in = two_slabs_across_a_gap();
  REQUIRE(core::check_tet_mesh(in).ok());
  REQUIRE(core::find_tet_surface_intersections(in).search.count() == 0);
  flow::SmoothInterfacesReport r[2];
  TetMesh out[2];
  for (int repair = 0; repair < 2; ++repair) {
    flow::SmoothInterfacesParams p;
    p.flow.flow = flow::FlowKind::Gho;
    p.repair_intersections = repair;
    out[repair] = in;
    r[repair] = flow::smooth_interfaces_with(out[repair], p, [&](SurfaceMesh& surf, const flow::GhoFlowParams&, const Progress&) {
      CHECK(push_wall(surf) > 50);
      return flow::GhoFlowReport{};
    });
  }
  const auto without = core::find_tet_surface_intersections(out[0]);
  const auto with = core::find_tet_surface_intersections(out[1]);
  INFO("without the repair " << without.search.count() << " pairs (" << without.boundary_boundary
                             << " boundary/boundary); with it: found " << r[1].intersections_found << " in "
                             << r[1].intersection_rounds << " rounds, " << r[1].intersection_halvings << " halvings, "
                             << r[1].intersection_reverted << " reverts, volume change " << r[1].max_relative_volume_change());
  // Without the repair the walls cross (and no tet inverts: there is none between them).
  CHECK(without.search.count() > 0);
  CHECK(without.boundary_boundary == int64_t(without.search.count()));
  CHECK(r[0].inverted == 0);
  // With it: none left, found where the plain run has them, no tet inverted, volumes restored.
  CHECK(r[1].intersections_found == without.search.count());
  CHECK(r[1].surface_intersections == 0);
  CHECK(with.search.count() == 0);
  CHECK(r[1].inverted == 0);
  CHECK(core::check_tet_mesh(out[1]).ok());
  CHECK(out[1].tets == in.tets);
  CHECK(r[1].max_relative_volume_change() < 0.01);
  // It undoes no more than it must: most of the push is kept away from the crossing.
  double moved = 0;
  for (std::size_t i = 0; i < in.vertices.size(); ++i) moved = std::max(moved, out[1].vertices[i].x() - in.vertices[i].x());
  CHECK(moved > 0.5);
}

TEST_CASE("surfaces of a GHO-smoothed tet mesh of two materials stay embedded", "[flow][intersections]") {
  TetMesh m = two_material_ball();
  flow::SmoothInterfacesParams p;
  p.flow.flow = flow::FlowKind::Gho;
  const flow::SmoothInterfacesReport r = flow::smooth_interfaces(m, p);
  CHECK(r.surface_intersections == 0);
  CHECK(core::find_tet_surface_intersections(m).search.count() == 0);
  CHECK(r.inverted == 0);
}

TEST_CASE("the tet smoothing reports monotone fractions up to 1 and gives the same mesh as without a Progress",
          "[flow][progress]") {
  const TetMesh in = two_material_ball();
  TetMesh m = in, plain = in;
  test::ProgressRecorder rec;
  flow::smooth_interfaces(m, {}, rec.progress());
  flow::smooth_interfaces(plain, {});
  CHECK(rec.monotone_to_one());
  CHECK(rec.fractions.size() >= 2);
  CHECK(rec.polls >= flow::SmoothInterfacesParams{}.flow.steps);  // at least one per flow step
  CHECK(m.vertices == plain.vertices);
}

TEST_CASE("a cancel request stops the tet smoothing at the poll that sees it with Error(Cancelled)", "[flow][progress]") {
  const TetMesh in = two_material_ball();
  test::ProgressRecorder full;
  {
    TetMesh m = in;
    flow::smooth_interfaces(m, {}, full.progress());
  }
  // In the flow's first steps, in the middle of the flow and in the interior's relaxation at the end.
  for (const int64_t at : {int64_t{1}, full.polls / 2, full.polls - 1}) {
    INFO("cancel at poll " << at << " of " << full.polls);
    TetMesh m = in;
    test::ProgressRecorder rec;
    rec.cancel_at = at;
    try {
      flow::smooth_interfaces(m, {}, rec.progress());
      FAIL("no exception");
    } catch (const Error& e) {
      CHECK(e.kind() == ErrorKind::Cancelled);
    }
    CHECK(rec.polls == at);
    CHECK((rec.fractions.empty() || rec.fractions.back() < 1.0));
  }
}

TEST_CASE("a cancel request stops the hex smoothing with Error(Cancelled)", "[flow][progress]") {
  const test::Sphere s{Eigen::Vector3d(11.6, 11.3, 11.45), 9.0};
  HexMesh m = mesh::dual_contour_hex(test::voxelise(24, [&](const Eigen::Vector3d& p) { return s.inside(p); }));
  test::ProgressRecorder full;
  {
    HexMesh copy = m;
    flow::smooth_hex_interfaces(copy, {}, full.progress());
  }
  CHECK(full.monotone_to_one());
  for (const int64_t at : {int64_t{1}, full.polls / 2, full.polls - 1}) {
    INFO("cancel at poll " << at << " of " << full.polls);
    HexMesh copy = m;
    test::ProgressRecorder rec;
    rec.cancel_at = at;
    CHECK_THROWS_MATCHES(flow::smooth_hex_interfaces(copy, {}, rec.progress()), Error,
                         Catch::Predicate<Error>([](const Error& e) { return e.kind() == ErrorKind::Cancelled; }));
    CHECK(rec.polls == at);
  }
}

TEST_CASE("flow volume targets: the correction ramps from the input's volumes to the targets and keeps them", "[flow]") {
  flow::GhoFlowParams p;
  p.steps = 10;
  p.target_ramp = 0.5;
  const std::map<uint16_t, double> before{{1, 100.0}, {2, 50.0}};
  CHECK(flow::flow_volume_target(p, before, 3) == before);  // no targets: the input's
  p.target_volumes = {{2, 60.0}, {7, 1.0}};                 // 7 is not in the mesh: left out
  CHECK(flow::flow_volume_target(p, before, 0).at(2) == Approx(50));
  CHECK(flow::flow_volume_target(p, before, 2).at(2) == Approx(54));
  CHECK(flow::flow_volume_target(p, before, 5).at(2) == Approx(60));
  CHECK(flow::flow_final_volumes(p, before).at(2) == Approx(60));
  CHECK(flow::flow_final_volumes(p, before).at(1) == Approx(100));  // not named: kept
  CHECK(flow::flow_final_volumes(p, before).count(7) == 0);
}

TEST_CASE("tet interfaces with volume targets: each material ends at its target, no tet inverted", "[flow]") {
  // The meshing grid of a head overstates a thin tissue: the flow takes it to the volume of the finer
  // labels (run --head's segmentation volumes). Here the inner ball grows 6% and the shell gives it.
  TetMesh m = two_material_ball();
  const auto before = core::tet_material_volume_map(m);
  const auto tets = m.tets;
  flow::SmoothInterfacesParams p;
  p.flow.flow = flow::FlowKind::Gho;
  p.flow.target_volumes = {{2, 1.06 * before.at(2)}, {1, before.at(1) - 0.06 * before.at(2)}};
  const flow::SmoothInterfacesReport r = flow::smooth_interfaces(m, p);
  CHECK(r.inverted == 0);
  CHECK(m.tets == tets);
  CHECK(core::check_tet_mesh(m).ok());
  const auto after = core::tet_material_volume_map(m);
  for (const auto& [mat, v] : p.flow.target_volumes) {
    INFO("material " << mat << " before " << before.at(mat) << " after " << after.at(mat) << " target " << v);
    CHECK(std::abs(after.at(mat) - v) < 0.002 * v);
  }
  CHECK(core::find_tet_surface_intersections(m).search.count() == 0);
}

namespace {

double min_joe_liu(const TetMesh& m) {
  double q = 1;
  for (const auto& t : m.tets)
    q = std::min(q, core::joe_liu(m.vertices[static_cast<std::size_t>(t[0])], m.vertices[static_cast<std::size_t>(t[1])],
                                  m.vertices[static_cast<std::size_t>(t[2])], m.vertices[static_cast<std::size_t>(t[3])]));
  return q;
}

std::size_t tets_below(const TetMesh& m, double q) {
  std::size_t n = 0;
  for (const auto& t : m.tets)
    n += core::joe_liu(m.vertices[static_cast<std::size_t>(t[0])], m.vertices[static_cast<std::size_t>(t[1])],
                       m.vertices[static_cast<std::size_t>(t[2])], m.vertices[static_cast<std::size_t>(t[3])]) < q;
  return n;
}

}  // namespace

TEST_CASE("gated interface moves never take the worst Joe-Liu below min(before, gate_joe_liu)", "[flow]") {
  // Targets far off (random displacements of up to 0.8 edge lengths), which straight moves would tangle.
  TetMesh m = two_material_ball();
  const flow::InterfaceSurface s = flow::extract_interfaces(m);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  std::vector<Eigen::Vector3d> target = s.surface.vertices;
  for (auto& x : target) x += Eigen::Vector3d(u(rng), u(rng), u(rng));
  std::vector<uint8_t> on_surface(m.vertices.size(), 0);
  for (int32_t v : s.tet_vertex) on_surface[static_cast<std::size_t>(v)] = 1;
  flow::SmoothInterfacesParams p;
  p.gate_sweeps = 0;  // the sweeps keep volumes, not Joe-Liu: the bound is the moves' own
  const std::vector<Eigen::Vector3d> input = m.vertices;
  const double before = min_joe_liu(m);
  flow::SmoothInterfacesReport r;
  flow::gated_interface_moves(m, input, s.tet_vertex, target, on_surface, p, r);
  INFO("min Joe-Liu before " << before << ", after " << min_joe_liu(m) << "; " << r.gate_short << " of "
                             << s.tet_vertex.size() << " short, gap rms " << r.gate_gap_rms);
  CHECK(min_joe_liu(m) >= std::min(before, p.gate_joe_liu) - 1e-12);
  CHECK(core::check_tet_mesh(m).ok());
  CHECK(r.gate_short > 0);                       // some targets cannot be reached
  CHECK(r.gate_short < s.tet_vertex.size());     // and some can
  CHECK(r.gate_gap_max <= 0.8 * std::sqrt(3.0) + 1e-9);
  // Only interface vertices moved.
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if (!on_surface[v]) CHECK(m.vertices[v] == input[v]);
}

TEST_CASE("after 100 GHO steps the gated moves leave fewer flattened tets, most of the smoothing and the volumes", "[flow]") {
  const TetMesh in = two_material_ball();
  flow::SmoothInterfacesReport rep[2];
  TetMesh out[2];
  for (int gated = 0; gated < 2; ++gated) {
    flow::SmoothInterfacesParams p;
    p.gate_rounds = gated ? 4 : 0;
    out[gated] = in;
    rep[gated] = flow::smooth_interfaces(out[gated], p);
    CHECK(rep[gated].inverted == 0);
    CHECK(core::check_tet_mesh(out[gated]).ok());
    CHECK(rep[gated].max_relative_volume_change() < 1e-4);
  }
  CHECK(rep[0].gate_short == 0);
  const std::size_t flat[2] = {tets_below(out[0], 0.1), tets_below(out[1], 0.1)};
  const double rms = rep[1].surface.rms_displacement;
  INFO("tets below Joe-Liu 0.1: straight " << flat[0] << ", gated " << flat[1] << "; gated: " << rep[1].gate_short
                                             << " short, gap rms " << rep[1].gate_gap_rms << " against the flow's rms displacement " << rms);
  CHECK(flat[1] < flat[0]);
  CHECK(min_joe_liu(out[1]) > min_joe_liu(out[0]));
  CHECK(rep[1].gate_gap_rms < 0.3 * rms);
}
