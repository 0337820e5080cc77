// Tet quality improvement with interfaces kept: smoothing, 2-3 swaps and edge removal together.
#include <catch2/catch.hpp>
#include <hewmesh/error.h>
#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/quality/improve_tet_mesh.h>

#include <zlib.h>

#include <algorithm>
#include <iterator>
#include <set>
#include <tuple>
#include <vector>

#include "improve_meshes.h"
#include "progress_recorder.h"
#include "test_support.h"

using namespace hewmesh;
using namespace hewmesh::quality;

namespace {

void check_improved(const TetMesh& in, const TetMesh& out, const ImproveTetMeshReport& r) {
  INFO("before: JL min " << r.before.joe_liu_min << " dihedral " << r.before.dihedral_min << ".."
                         << r.before.dihedral_max << "; after: JL min " << r.after.joe_liu_min << " dihedral "
                         << r.after.dihedral_min << ".." << r.after.dihedral_max << "; passes " << r.passes.size()
                         << " (" << r.stop_reason << ")");
  const auto check = core::check_tet_mesh(out);
  INFO(check.summary());
  CHECK(check.ok());
  CHECK(r.after.inverted == 0);
  CHECK(r.after.joe_liu_min > r.before.joe_liu_min);
  CHECK(r.after.dihedral_min > r.before.dihedral_min);
  // Interfaces: the same faces with the same material pairs, within the deviation gate of the input. The
  // outer boundary changes only by cap removals: each takes two boundary faces away and exposes two.
  auto split = [](const TetMesh& m) {
    std::pair<std::set<std::tuple<int32_t, int32_t, int32_t, int, int>>, std::set<std::tuple<int32_t, int32_t, int32_t, int, int>>> s;
    for (const auto& f : test::interface_faces(m)) (std::get<3>(f) < 0 ? s.second : s.first).insert(f);
    return s;
  };
  const auto [faces_in, boundary_in] = split(in);
  const auto [faces_out, boundary_out] = split(out);
  // Interface caps moved to the other material change two interface faces each.
  std::vector<std::tuple<int32_t, int32_t, int32_t, int, int>> moved;
  std::set_difference(faces_in.begin(), faces_in.end(), faces_out.begin(), faces_out.end(), std::back_inserter(moved));
  INFO("cap relabels " << r.cap_relabel.successes);
  CHECK(static_cast<int64_t>(moved.size()) <= 2 * r.cap_relabel.successes);
  CHECK(faces_out.size() == faces_in.size());
  CHECK(boundary_out.size() == boundary_in.size());
  std::vector<std::tuple<int32_t, int32_t, int32_t, int, int>> gone;
  std::set_difference(boundary_in.begin(), boundary_in.end(), boundary_out.begin(), boundary_out.end(),
                      std::back_inserter(gone));
  INFO("cap removals " << r.cap_removal.successes);
  CHECK(static_cast<int64_t>(gone.size()) <= 2 * r.cap_removal.successes);
  // The gate bounds each moved vertex's own star; neighbours' later moves can add a little to a triangle's
  // distance from the input, so the whole surface is held to 1.5 × the gate (and below half a voxel).
  CHECK(r.interface_after.hausdorff <= 1.5 * r.max_surface_deviation);
  CHECK(r.interface_after.hausdorff < 0.5);
  CHECK(r.max_relative_volume_change < 0.01);
  for (const auto& p : r.passes) {
    CHECK(p.flip_23.successes <= p.flip_23.attempts);
    CHECK(p.smoothing.successes <= p.smoothing.attempts);
  }
}

}  // namespace

TEST_CASE("improving a perturbed two-material sphere mesh raises the worst quality and keeps its interfaces",
          "[quality][improve]") {
  const TetMesh base = mesh::dual_contour_tet(test::nested_spheres(18, 4.5, 7.5));
  TetMesh in = base;
  test::perturb(in, 0.35, 21);
  ImproveTetMeshParams p;
  p.check_each_pass = true;
  ImproveTetMeshReport r;
  const TetMesh out = improve_tet_mesh(in, p, &r);
  check_improved(in, out, r);
  CHECK(r.after.joe_liu_min > 0.2);
  CHECK(r.flip_23.successes + r.flip_32.successes + r.flip_44.successes + r.edge_removal_5plus.successes > 0);
  CHECK(r.smoothing.successes > 0);
  CHECK(r.surface_vertices > 0);
  CHECK(r.interior_vertices > 0);
}

// measure_pass looks only at the tets whose Joe–Liu allows an extreme dihedral angle (Joe–Liu <= √2 sin θ);
// with no volume restoration or crossing repair after the last pass, its summary must be that of the full measurement of the
// output, whichever band of tets held the extremes.
TEST_CASE("the per-pass quality summary equals the full measurement of the mesh after the pass",
          "[quality][improve]") {
  for (const auto& [amount, passes] : {std::pair{0.0, 1}, {0.1, 1}, {0.3, 1}, {0.3, 2}, {0.3, 3}, {0.3, 5}}) {
    const TetMesh base = mesh::dual_contour_tet(test::nested_spheres(14, 3.5, 6));
    TetMesh in = base;
    if (amount > 0) test::perturb(in, amount, 40 + passes);
    ImproveTetMeshParams p;
    p.max_passes = passes;
    p.restore_volumes = false;
    p.parts = 1;           // the whole mesh, and nothing after the last pass
    p.cleanup_rounds = 0;
    p.repair_crossings = false;  // (it moves vertices after the last pass where the passes crossed surfaces)
    p.min_pass_gain = -1;  // run every pass
    p.min_pass_angle = -1;
    ImproveTetMeshReport r;
    const TetMesh out = improve_tet_mesh(in, p, &r);
    INFO("perturbation " << amount << ", passes " << passes << " run " << r.passes.size() << " (" << r.stop_reason << ")");
    REQUIRE(!r.passes.empty());
    const auto& last = r.passes.back();
    CHECK(last.tets == static_cast<int64_t>(out.tets.size()));
    CHECK(last.joe_liu_min == Approx(r.after.joe_liu_min).margin(1e-12));
    CHECK(last.dihedral_min == Approx(r.after.dihedral_min).margin(1e-9));
    CHECK(last.dihedral_max == Approx(r.after.dihedral_max).margin(1e-9));
  }
}

TEST_CASE("improving random three- and four-material blob meshes keeps every interface face and volume",
          "[quality][improve]") {
  for (int materials : {3, 4}) {
    TetMesh in = mesh::dual_contour_tet(test::random_blobs(16, materials, 100 + materials));
    test::perturb(in, 0.3, 5 + materials);
    ImproveTetMeshParams p;
    p.max_passes = 4;
    p.check_each_pass = true;
    ImproveTetMeshReport r;
    const TetMesh out = improve_tet_mesh(in, p, &r);
    INFO("materials " << materials);
    check_improved(in, out, r);
    CHECK(r.curve_vertices > 0);
  }
}

TEST_CASE("improvement with only topological operations leaves every vertex where it was", "[quality][improve]") {
  TetMesh in = mesh::dual_contour_tet(test::nested_spheres(14, 3.5, 5.5));
  test::perturb(in, 0.35, 9);
  ImproveTetMeshParams p;
  p.smoothing = false;
  p.edge_split = false;  // a split adds a vertex and places it
  p.cap_removal = false;  // exposes boundary faces off the input surface (test_remove_cap.cpp)
  p.surface_offsets = false;  // moves surface vertices off their interface (offset_surface_vertex.h)
  p.check_each_pass = true;
  ImproveTetMeshReport r;
  const TetMesh out = improve_tet_mesh(in, p, &r);
  CHECK(out.vertices == in.vertices);
  CHECK(r.smoothing.attempts == 0);
  CHECK(r.after.joe_liu_min >= r.before.joe_liu_min);
  CHECK(r.interface_after.hausdorff < 1e-12);
  CHECK(test::interface_faces(out) == test::interface_faces(in));
  CHECK(core::check_tet_mesh(out).ok());
}

TEST_CASE("edge splits add interior vertices only: old vertices stay, interfaces and material volumes are kept "
          "exactly, the worst quality rises",
          "[quality][improve]") {
  TetMesh in = mesh::dual_contour_tet(test::random_blobs(11, 3, 77));
  test::perturb(in, 0.35, 4);
  ImproveTetMeshParams p;
  p.max_passes = 1;
  p.smoothing = false;
  p.face_swaps = false;
  p.edge_removal = false;
  p.cap_removal = false;  // moves surface faces (test_remove_cap.cpp)
  p.surface_offsets = false;  // moves surface vertices (offset_surface_vertex.h)
  p.split_below = 0.6;
  p.check_each_pass = true;
  ImproveTetMeshReport r;
  const TetMesh out = improve_tet_mesh(in, p, &r);
  INFO("splits " << r.edge_split.successes << "/" << r.edge_split.attempts);
  CHECK(r.edge_split.successes > 0);
  CHECK(r.edge_split.successes <= r.edge_split.attempts);
  REQUIRE(out.vertices.size() == in.vertices.size() + static_cast<std::size_t>(r.edge_split.successes));
  CHECK(std::equal(in.vertices.begin(), in.vertices.end(), out.vertices.begin()));
  CHECK(test::interface_faces(out) == test::interface_faces(in));
  CHECK(r.interface_after.hausdorff < 1e-12);
  CHECK(r.max_relative_volume_change < 1e-9);
  CHECK(r.after.inverted == 0);
  CHECK(r.after.joe_liu_min >= r.before.joe_liu_min);
  CHECK(core::check_tet_mesh(out).ok());
}

TEST_CASE("improving in parts (slabs at once, then the bands round their cuts) keeps every interface face and "
          "volume, and its result does not depend on the number of threads",
          "[quality][improve][parts]") {
  TetMesh in = mesh::dual_contour_tet(test::random_blobs(18, 4, 31));
  test::perturb(in, 0.35, 12);
  ImproveTetMeshParams p;
  p.parts = 3;
  p.min_part_tets = 1;  // the default keeps meshes below 500 k tets whole
  p.max_passes = 5;
  p.check_each_pass = true;
  p.threads = 3;
  ImproveTetMeshReport r;
  const TetMesh out = improve_tet_mesh(in, p, &r);
  check_improved(in, out, r);
  CHECK(r.parts == 3);
  CHECK(r.locked_vertices > 0);
  CHECK(r.band_tets > 0);
  CHECK(r.band_tets < static_cast<int64_t>(out.tets.size()));
  bool phase1 = false, phase2 = false;
  for (const auto& pass : r.passes) {
    phase1 |= pass.phase == 1;
    phase2 |= pass.phase == 2;
  }
  CHECK(phase1);
  CHECK(phase2);
  // part_passes bounds the slabs' passes only.
  const auto phase_passes = [](const ImproveTetMeshReport& rr, int phase) {
    int n = 0;
    for (const auto& pass : rr.passes) n += pass.phase == phase;
    return n;
  };
  REQUIRE(phase_passes(r, 1) > 2);
  {
    ImproveTetMeshParams q = p;
    q.part_passes = 2;
    ImproveTetMeshReport r2;
    const TetMesh out2 = improve_tet_mesh(in, q, &r2);
    check_improved(in, out2, r2);
    CHECK(phase_passes(r2, 1) == 2);
    CHECK(phase_passes(r2, 2) >= 1);  // the bands still run
  }
  p.threads = 1;
  ImproveTetMeshReport r1;
  const TetMesh out1 = improve_tet_mesh(in, p, &r1);
  CHECK(out1.vertices == out.vertices);
  CHECK(out1.tets == out.tets);
  CHECK(out1.materials == out.materials);
}

TEST_CASE("the cleanup re-improves the regions round the tets short of the targets: it counts them on the "
          "mesh the passes left and never lowers the worst quality",
          "[quality][improve][cleanup]") {
  TetMesh in = mesh::dual_contour_tet(test::random_blobs(16, 3, 5));
  test::perturb(in, 0.4, 3);
  ImproveTetMeshParams p;
  p.max_passes = 1;  // leave tets short of the targets for the cleanup
  p.split_below = 0;  // (no splits: the passes leave more behind)
  p.check_each_pass = true;
  p.cleanup_rounds = 0;
  ImproveTetMeshReport r0;
  const TetMesh out0 = improve_tet_mesh(in, p, &r0);
  int64_t short0 = 0;
  for (const auto& t : out0.tets) {
    const auto& a = out0.vertices[static_cast<std::size_t>(t[0])];
    const auto& b = out0.vertices[static_cast<std::size_t>(t[1])];
    const auto& c = out0.vertices[static_cast<std::size_t>(t[2])];
    const auto& d = out0.vertices[static_cast<std::size_t>(t[3])];
    bool bad = core::joe_liu(a, b, c, d) < p.cleanup_joe_liu;
    for (double angle : core::dihedral_angles(a, b, c, d))
      bad = bad || angle < p.cleanup_min_dihedral || angle > p.cleanup_max_dihedral;
    short0 += bad;
  }
  REQUIRE(short0 > 0);
  CHECK(r0.cleanup_short_tets.empty());
  p.cleanup_rounds = 2;
  ImproveTetMeshReport r;
  const TetMesh out = improve_tet_mesh(in, p, &r);
  check_improved(in, out, r);
  REQUIRE(!r.cleanup_short_tets.empty());
  CHECK(r.cleanup_short_tets[0] == short0);
  CHECK(r.cleanup_tets > 0);
  CHECK(r.after.joe_liu_min >= r0.after.joe_liu_min);
  bool phase3 = false;
  for (const auto& pass : r.passes) phase3 |= pass.phase == 3;
  CHECK(phase3);
}

TEST_CASE("an inverted input tet is refused with InvalidInput", "[quality][improve]") {
  TetMesh in = mesh::dual_contour_tet(test::nested_spheres(8, 2.0, 3.0));
  std::swap(in.tets[0][0], in.tets[0][1]);
  CHECK_THROWS_AS(improve_tet_mesh(in), Error);
}

TEST_CASE("improving a perturbed BrainWeb phantom crop keeps its CSF, GM and WM interfaces and inverts nothing",
          "[quality][improve][data]") {
  const auto path = test::shared_data_file("brainweb/phantom_1.0mm_normal_crisp.rawb.gz");
  if (path.empty()) HEWMESH_SKIP("BrainWeb phantom absent");
  const int64_t NX = 181, NY = 217, NZ = 181;
  std::vector<uint8_t> raw(static_cast<std::size_t>(NX * NY * NZ));
  gzFile f = gzopen(path.string().c_str(), "rb");
  REQUIRE(f != nullptr);
  const int n = gzread(f, raw.data(), static_cast<unsigned>(raw.size()));
  gzclose(f);
  REQUIRE(n == static_cast<int>(raw.size()));
  // A 22 mm cube through the left cortex: CSF = 1, GM = 2 (+8), WM = 3.
  const int64_t s = 22, x0 = 33, y0 = 98, z0 = 88;
  LabelVolume labels(Grid::axis_aligned({s, s, s}, {1, 1, 1}));
  for (int64_t z = 0; z < s; ++z)
    for (int64_t y = 0; y < s; ++y)
      for (int64_t x = 0; x < s; ++x) {
        const uint8_t l = raw[static_cast<std::size_t>((x0 + x) + NX * ((y0 + y) + NY * (z0 + z)))];
        labels.at(x, y, z) = l == 1 ? 1 : (l == 2 || l == 8) ? 2 : l == 3 ? 3 : 0;
      }
  TetMesh in = mesh::dual_contour_tet(labels);
  REQUIRE(in.material_list().size() >= 3);
  test::perturb(in, 0.3, 2);
  ImproveTetMeshParams p;
  p.max_passes = 3;  // brain-scale runs are tools/bench/bench_improve's; this checks the invariants on real labels
  p.check_each_pass = true;
  ImproveTetMeshReport r;
  const TetMesh out = improve_tet_mesh(in, p, &r);
  check_improved(in, out, r);
}

TEST_CASE("the rescue round widens the interface gate only where tets are still short of the bounds after the "
          "cleanup, and counts them before and after",
          "[quality][improve][cleanup]") {
  TetMesh in = mesh::dual_contour_tet(test::random_blobs(16, 3, 5));
  test::perturb(in, 0.4, 3);
  ImproveTetMeshParams p;
  p.max_passes = 1;  // leave tets past the bounds for the cleanup and the rescue
  p.split_below = 0;
  p.cleanup_rounds = 1;
  p.surface_deviation_fraction = 0.02;  // a tight gate: surface vertices can hardly move
  p.check_each_pass = true;
  const auto past_bounds = [&](const TetMesh& m) {
    int64_t n = 0;
    for (const auto& t : m.tets) {
      const auto& a = m.vertices[static_cast<std::size_t>(t[0])];
      const auto& b = m.vertices[static_cast<std::size_t>(t[1])];
      const auto& c = m.vertices[static_cast<std::size_t>(t[2])];
      const auto& d = m.vertices[static_cast<std::size_t>(t[3])];
      bool bad = core::joe_liu(a, b, c, d) < p.rescue_joe_liu;
      for (double angle : core::dihedral_angles(a, b, c, d)) bad = bad || angle < p.rescue_min_dihedral || angle > p.rescue_max_dihedral;
      n += bad;
    }
    return n;
  };
  p.rescue_deviation_scale = 1;  // off
  ImproveTetMeshReport r0;
  const TetMesh out0 = improve_tet_mesh(in, p, &r0);
  CHECK(r0.rescue_short_tets == 0);
  const int64_t left0 = past_bounds(out0);
  REQUIRE(left0 > 0);
  p.rescue_deviation_scale = 1.3;
  ImproveTetMeshReport r;
  const TetMesh out = improve_tet_mesh(in, p, &r);
  check_improved(in, out, r);
  INFO("past the bounds: " << left0 << " without the rescue; rescue " << r.rescue_short_tets << " -> " << r.rescue_left_tets);
  CHECK(r.rescue_short_tets == left0);  // the same mesh up to the rescue
  CHECK(r.rescue_left_tets == past_bounds(out));
  CHECK(r.rescue_left_tets <= r.rescue_short_tets);
  CHECK(r.after.joe_liu_min >= r0.after.joe_liu_min);
  CHECK(r.interface_after.hausdorff <= 1.5 * 1.3 * r.max_surface_deviation);
}

namespace {

// The improver on a perturbed blob mesh (whole, or in three parts on three threads) with a Progress.
TetMesh improve_with_progress(const TetMesh& in, bool parts, test::ProgressRecorder& rec) {
  ImproveTetMeshParams p;
  p.max_passes = 4;
  if (parts) {
    p.parts = 3;
    p.min_part_tets = 1;
    p.threads = 3;
  }
  return improve_tet_mesh(in, p, nullptr, rec.progress());
}

}  // namespace

TEST_CASE("the improver reports monotone fractions up to 1, polls for cancellation throughout, and gives the "
          "same mesh as without a Progress",
          "[quality][improve][progress]") {
  TetMesh in = mesh::dual_contour_tet(test::random_blobs(16, 3, 5));
  test::perturb(in, 0.4, 3);
  for (const bool parts : {false, true}) {
    INFO((parts ? "in parts" : "whole"));
    test::ProgressRecorder rec;
    const TetMesh out = improve_with_progress(in, parts, rec);
    CHECK(rec.monotone_to_one());
    CHECK(rec.fractions.size() >= 2);
    CHECK(rec.polls > 20);
    ImproveTetMeshParams p;
    p.max_passes = 4;
    if (parts) p.parts = 3, p.min_part_tets = 1, p.threads = 3;
    const TetMesh plain = improve_tet_mesh(in, p);
    CHECK(out.vertices == plain.vertices);
    CHECK(out.tets == plain.tets);
  }
}

TEST_CASE("a cancel request stops the improver at the poll that sees it, on every thread of the parts, with "
          "Error(Cancelled)",
          "[quality][improve][progress]") {
  TetMesh in = mesh::dual_contour_tet(test::random_blobs(16, 3, 5));
  test::perturb(in, 0.4, 3);
  for (const bool parts : {false, true}) {
    test::ProgressRecorder full;
    improve_with_progress(in, parts, full);
    // Early (the first passes), in the middle and near the end (the cleanup).
    for (const int64_t at : {int64_t{1}, full.polls / 2, full.polls - 2}) {
      INFO((parts ? "in parts" : "whole") << ", cancel at poll " << at << " of " << full.polls);
      test::ProgressRecorder rec;
      rec.cancel_at = at;
      try {
        improve_with_progress(in, parts, rec);
        FAIL("no exception");
      } catch (const Error& e) {
        CHECK(e.kind() == ErrorKind::Cancelled);
      }
      // The answer "cancel" is asked for once: every later check, on any thread, knows it already.
      CHECK(rec.polls == at);
      CHECK((rec.fractions.empty() || rec.fractions.back() < 1.0));
    }
  }
}
