// Boundary cap removal: a tet with two faces on the outer boundary goes away when the boundary stays a
// closed 2-manifold, the volume budget and the deviation gate allow it.
#include <catch2/catch.hpp>
#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/quality/improve_tet_mesh.h>
#include <hewmesh/quality/remove_cap.h>
#include <hewmesh/quality/surface_deviation.h>
#include <hewmesh/core/tet_quality.h>

#include <algorithm>
#include <utility>

using namespace hewmesh;
using namespace hewmesh::quality;

namespace {

void add_tet(TetMesh& m, std::array<int32_t, 4> k, uint16_t material = 1) {
  const auto& p = m.vertices;
  if (core::signed_volume(p[static_cast<std::size_t>(k[0])], p[static_cast<std::size_t>(k[1])], p[static_cast<std::size_t>(k[2])],
                    p[static_cast<std::size_t>(k[3])]) < 0)
    std::swap(k[2], k[3]);
  m.tets.push_back(k);
  m.materials.push_back(material);
}

double volume(const TetMesh& m) {
  double v = 0;
  for (const auto& k : m.tets)
    v += core::signed_volume(m.vertices[static_cast<std::size_t>(k[0])], m.vertices[static_cast<std::size_t>(k[1])],
                       m.vertices[static_cast<std::size_t>(k[2])], m.vertices[static_cast<std::size_t>(k[3])]);
  return v;
}

// An n³ box of Kuhn-subdivided cubes (edge h = 1) whose top squares are split along (i,j)-(i+1,j+1); in the
// square at (ci, cj) that diagonal is pulled down by `dip`, and a flat cap (a, b on the other diagonal, c, d
// the dipped one) fills the valley: it is the last tet. Returns the cap's vertices {a, b, c, d}.
std::array<int32_t, 4> capped_box(TetMesh& m, int n, int ci, int cj, double dip) {
  auto id = [n](int i, int j, int k) { return static_cast<int32_t>((k * (n + 1) + j) * (n + 1) + i); };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) m.vertices.emplace_back(i, j, k);
  const std::array<std::array<int, 3>, 6> perms{{{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (const auto& p : perms) {
          std::array<int, 3> x{i, j, k};
          std::array<int32_t, 4> t{};
          t[0] = id(x[0], x[1], x[2]);
          for (int s = 0; s < 3; ++s) {
            x[static_cast<std::size_t>(p[static_cast<std::size_t>(s)])]++;
            t[static_cast<std::size_t>(s) + 1] = id(x[0], x[1], x[2]);
          }
          add_tet(m, t);
        }
  const int32_t a = id(ci + 1, cj, n), b = id(ci, cj + 1, n), c = id(ci, cj, n), d = id(ci + 1, cj + 1, n);
  m.vertices[static_cast<std::size_t>(c)].z() -= dip;
  m.vertices[static_cast<std::size_t>(d)].z() -= dip;
  add_tet(m, {a, b, c, d});
  return {a, b, c, d};
}

}  // namespace

TEST_CASE("a flat boundary cap is removed, leaving a valid mesh within the volume budget and the deviation gate",
          "[quality][improve][cap]") {
  TetMesh in;
  capped_box(in, 3, 1, 1, 0.15);
  const auto check_in = core::check_tet_mesh(in);
  INFO(check_in.summary());
  REQUIRE(check_in.ok());
  const auto cap_id = static_cast<int32_t>(in.tets.size() - 1);
  const auto& k = in.tets.back();
  const double cap_volume = core::signed_volume(in.vertices[static_cast<std::size_t>(k[0])], in.vertices[static_cast<std::size_t>(k[1])],
                                          in.vertices[static_cast<std::size_t>(k[2])], in.vertices[static_cast<std::size_t>(k[3])]);
  REQUIRE(core::joe_liu(in.vertices[static_cast<std::size_t>(k[0])], in.vertices[static_cast<std::size_t>(k[1])],
                  in.vertices[static_cast<std::size_t>(k[2])], in.vertices[static_cast<std::size_t>(k[3])]) < 0.3);

  SECTION("removed: valid, volume within budget, exposed faces within the gate") {
    core::TetConnectivity mesh(in);
    VertexRoles roles = classify_vertices(mesh);
    VolumeBudget budget = make_volume_budget(mesh, 0.005);
    REQUIRE(remove_cap(mesh, roles, cap_id, {}, 0.2, &budget) == core::OpOutcome::Applied);
    const TetMesh out = mesh.to_mesh();
    const auto check = core::check_tet_mesh(out);
    INFO(check.summary());
    CHECK(check.ok());
    CHECK(out.tets.size() == in.tets.size() - 1);
    CHECK(std::abs(volume(in) - volume(out) - cap_volume) < 1e-9);
    CHECK(std::abs(budget.change[1]) <= 0.005 * budget.reference[1]);
    REQUIRE(roles.caps.size() == 1);
    const double dev = cap_deviation(roles, mesh.vertices, 0);
    CHECK(dev > 0);
    CHECK(dev <= 0.2);
    CHECK(measure_surface_deviation(roles, mesh.vertices).hausdorff >= dev - 1e-12);
    // The vertices of the exposed faces are now gated on them: pulling c far down is refused.
    const int32_t c = roles.caps[0].exposed[0][0];
    CHECK_FALSE(fan_within(roles, mesh.vertices, c, mesh.vertices[static_cast<std::size_t>(c)] - Eigen::Vector3d(0, 0, 1), 0.2));
  }
  SECTION("refused by the deviation gate and by the volume budget") {
    core::TetConnectivity mesh(in);
    VertexRoles roles = classify_vertices(mesh);
    VolumeBudget budget = make_volume_budget(mesh, 0.0);
    CHECK(remove_cap(mesh, roles, cap_id, {}, 0.2, &budget) == core::OpOutcome::Failed);
    CHECK(remove_cap(mesh, roles, cap_id, {}, 0.01, nullptr) == core::OpOutcome::Failed);
    CHECK(mesh.alive(cap_id));
    CHECK(roles.caps.empty());
  }
  SECTION("a good tet on the boundary is left") {
    core::TetConnectivity mesh(in);
    VertexRoles roles = classify_vertices(mesh);
    RemoveCapParams p;
    p.below_joe_liu = 0;
    p.min_dihedral = 0;
    p.max_dihedral = 180;
    CHECK(remove_cap(mesh, roles, cap_id, p, 0.2, nullptr) == core::OpOutcome::NotApplicable);
  }
  SECTION("improve_tet_mesh removes it and reports the removal") {
    ImproveTetMeshParams p;
    p.check_each_pass = true;
    // The other operations repair this cap otherwise (smoothing lifts c and d, cd is an interior edge that
    // edge removal and splits reach), which is fine but tests nothing here.
    p.smoothing = p.face_swaps = p.edge_removal = p.edge_split = false;
    ImproveTetMeshReport r;
    const TetMesh out = improve_tet_mesh(in, p, &r);
    CHECK(core::check_tet_mesh(out).ok());
    CHECK(r.cap_removal.successes >= 1);
    CHECK(r.cap_removal.successes <= r.cap_removal.attempts);
    CHECK(r.after.joe_liu_min > r.before.joe_liu_min);
    CHECK(r.max_relative_volume_change <= p.max_volume_change + 1e-12);
    CHECK(r.interface_after.hausdorff <= r.max_surface_deviation + 1e-9);
    ImproveTetMeshParams off = p;
    off.cap_removal = false;
    ImproveTetMeshReport r_off;
    improve_tet_mesh(in, off, &r_off);
    CHECK(r_off.cap_removal.attempts == 0);
  }
}

TEST_CASE("a cap whose removal would make a non-manifold boundary edge is left", "[quality][improve][cap]") {
  // Cap abcd on two tets acde and bcdf whose faces cde and cdf are on the boundary: removing the cap
  // would leave four boundary faces at edge cd.
  TetMesh in;
  in.vertices = {{0.5, 1, 0.1}, {0.5, -1, 0.1}, {0, 0, 0}, {1, 0, 0}, {0.5, 1, -1}, {0.5, -1, -1}};
  add_tet(in, {0, 1, 2, 3});
  add_tet(in, {0, 2, 3, 4});
  add_tet(in, {1, 2, 3, 5});
  const auto check_in = core::check_tet_mesh(in);
  INFO(check_in.summary());
  REQUIRE(check_in.ok());
  // The removal by hand breaks the mesh, so the refusal below is what keeps it valid.
  TetMesh removed = in;
  removed.tets.erase(removed.tets.begin());
  removed.materials.erase(removed.materials.begin());
  CHECK_FALSE(core::check_tet_mesh(removed).ok());
  core::TetConnectivity mesh(in);
  VertexRoles roles = classify_vertices(mesh);
  CHECK(remove_cap(mesh, roles, 0, {}, 10.0, nullptr) == core::OpOutcome::NotApplicable);
  CHECK(mesh.live_tet_count() == 3);
}

TEST_CASE("an interface cap goes to the material on its other side, keeping every material's surface manifold",
          "[quality][improve][cap]") {
  // The capped box with two tets of material 2 over the cap's faces abc and abd (apex e above ab).
  TetMesh in;
  const auto v = capped_box(in, 3, 1, 1, 0.15);
  const int32_t a = v[0], b = v[1], c = v[2], d = v[3];
  in.vertices.push_back(0.5 * (in.vertices[static_cast<std::size_t>(a)] + in.vertices[static_cast<std::size_t>(b)]) +
                        Eigen::Vector3d(0, 0, 0.5));
  const auto e = static_cast<int32_t>(in.vertices.size() - 1);
  add_tet(in, {a, b, c, e}, 2);
  add_tet(in, {a, b, d, e}, 2);
  const auto check_in = core::check_tet_mesh(in);
  INFO(check_in.summary());
  REQUIRE(check_in.ok());
  const auto cap_id = static_cast<int32_t>(in.tets.size() - 3);
  RemoveCapParams on;
  on.interfaces = true;
  SECTION("left alone by default (boundary caps only)") {
    core::TetConnectivity mesh(in);
    VertexRoles roles = classify_vertices(mesh);
    CHECK(remove_cap(mesh, roles, cap_id, {}, 0.2, nullptr) == core::OpOutcome::NotApplicable);
  }
  SECTION("relabelled: valid, material 2 gains what material 1 loses") {
    core::TetConnectivity mesh(in);
    VertexRoles roles = classify_vertices(mesh);
    CapKind kind = CapKind::Boundary;
    REQUIRE(remove_cap(mesh, roles, cap_id, on, 0.2, nullptr, &kind) == core::OpOutcome::Applied);
    CHECK(kind == CapKind::Interface);
    const TetMesh out = mesh.to_mesh();
    const auto check = core::check_tet_mesh(out);
    INFO(check.summary());
    CHECK(check.ok());
    CHECK(out.tets.size() == in.tets.size());
    CHECK(out.materials[static_cast<std::size_t>(cap_id)] == 2);
    CHECK(std::abs(volume(out) - volume(in)) < 1e-12);
    REQUIRE(roles.caps.size() == 1);
    CHECK(cap_deviation(roles, mesh.vertices, 0) <= 0.2);
  }
  SECTION("refused by material 2's volume budget (the cap is a large part of it)") {
    core::TetConnectivity mesh(in);
    VertexRoles roles = classify_vertices(mesh);
    VolumeBudget budget = make_volume_budget(mesh, 0.005);
    CHECK(remove_cap(mesh, roles, cap_id, on, 0.2, &budget) == core::OpOutcome::Failed);
    CHECK(mesh.materials[static_cast<std::size_t>(cap_id)] == 1);
  }
  SECTION("refused when cd lies on an interface (material 1 would get four surface faces at cd)") {
    TetMesh in2 = in;
    // Make one box tet at cd (not the cap) material 3.
    for (std::size_t t = 0; t + 3 < in2.tets.size(); ++t) {
      const auto& k = in2.tets[t];
      if (std::count(k.begin(), k.end(), c) && std::count(k.begin(), k.end(), d)) {
        in2.materials[t] = 3;
        break;
      }
    }
    core::TetConnectivity mesh(in2);
    VertexRoles roles = classify_vertices(mesh);
    CHECK(remove_cap(mesh, roles, cap_id, on, 0.2, nullptr) == core::OpOutcome::NotApplicable);
  }
}
