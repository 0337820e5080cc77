// Balancing a head's meshing grid back to its labels' volumes under the head's contact rules.
#include <catch2/catch.hpp>
#include <hewmesh/core/material_contacts.h>
#include <hewmesh/error.h>
#include <hewmesh/mesh/balance_label_volumes.h>
#include <hewmesh/mesh/downsample_labels.h>
#include <hewmesh/segment/head_tissues.h>
#include <hewmesh/segment/head_topology.h>

#include <algorithm>
#include <cmath>
#include <map>

using namespace hewmesh;
using namespace hewmesh::segment;

namespace {

// A 1 mm head on a grid whose sides are not multiples of 3: wobbly nested shells (radii varying with
// direction, as a real head's do) with a 5 mm scalp, a skull of 3–6 mm, a CSF layer of 1.5–8.5 mm (by
// default), a folded GM ribbon and two ventricles: skull and CSF are mostly thinner than two of the 3 mm
// cells it is meshed on.
LabelVolume thin_layered_head(double csf_mean = 5, double csf_swing = 3.5, double skull_mean = 4.5, double skull_swing = 1.5) {
  const std::array<int64_t, 3> n{97, 103, 92};
  LabelVolume l(Grid::axis_aligned(n, {1, 1, 1}), kHeadBackground);
  const double cx = 48.3, cy = 51.1, cz = 45.7;
  for (int64_t z = 0; z < n[2]; ++z)
    for (int64_t y = 0; y < n[1]; ++y)
      for (int64_t x = 0; x < n[0]; ++x) {
        const double dx = x - cx, dy = (y - cy) / 1.08, dz = z - cz;
        const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
        const double th = std::atan2(dy, dx), ph = std::acos(std::clamp(dz / std::max(r, 1e-9), -1.0, 1.0));
        const double wob = 1.5 * std::sin(3 * th) * std::sin(2 * ph) + 0.8 * std::cos(5 * ph);
        const double fold = 2.5 * std::sin(7 * th + 1.3) * std::sin(6 * ph);  // sulci in the GM ribbon
        const double R = 44 + wob;
        uint16_t v = kHeadBackground;
        if (r < R) v = kHeadScalp;
        const double skull = skull_mean + skull_swing * std::cos(3 * th + ph), csf = csf_mean + csf_swing * std::sin(2 * th) * std::sin(ph);
        if (r < R - 5) v = kHeadSkull;
        if (r < R - 5 - skull) v = kHeadCsf;
        if (r < R - 5 - skull - csf) v = kHeadGm;
        if (r < R - 9.5 - skull - csf + fold) v = kHeadWm;
        const double v1 = std::hypot((x - cx - 5) / 3.0, (y - cy) / 8.0, (z - cz) / 3.0);
        const double v2 = std::hypot((x - cx + 5) / 3.0, (y - cy) / 8.0, (z - cz) / 3.0);
        if (v1 < 1 || v2 < 1) v = kHeadCsf;
        l.at(x, y, z) = v;
      }
  return l;
}

std::map<uint16_t, double> volumes(const LabelVolume& l) {
  std::map<uint16_t, double> v;
  const double cell = l.grid.spacing[0] * l.grid.spacing[1] * l.grid.spacing[2];
  for (uint16_t x : l.data) v[x] += cell;
  return v;
}

double worst_percent(const LabelVolume& coarse, const LabelVolume& fine) {
  const auto c = volumes(coarse), f = volumes(fine);
  double worst = 0;
  for (const auto& [l, v] : f)
    if (l != kHeadBackground) worst = std::max(worst, 100 * std::abs((c.count(l) ? c.at(l) : 0.0) - v) / v);
  return worst;
}

// Forbidden pairs sharing a face, an edge or a corner; with `closed`, CSF, GM or WM on the grid's border too.
int64_t violations(const LabelVolume& l, bool closed) {
  int64_t n = 0;
  for (const auto& c : core::forbidden_contacts(core::label_contacts(l, core::ContactConnectivity::Full),
                                                head_forbidden_contacts(!closed)))
    n += c.count;
  if (closed)
    for (int64_t z = 0; z < l.grid.dims[2]; ++z)
      for (int64_t y = 0; y < l.grid.dims[1]; ++y)
        for (int64_t x = 0; x < l.grid.dims[0]; ++x) {
          const bool border = x == 0 || y == 0 || z == 0 || x + 1 == l.grid.dims[0] || y + 1 == l.grid.dims[1] ||
                              z + 1 == l.grid.dims[2];
          const uint16_t v = l.at(x, y, z);
          n += border && (v == kHeadCsf || v == kHeadGm || v == kHeadWm);
        }
  return n;
}

mesh::BalanceLabelVolumesParams head_rules(bool closed) {
  mesh::BalanceLabelVolumesParams p;
  p.forbidden = head_forbidden_contacts(!closed);
  if (closed) p.outside = kHeadBackground;
  p.sink = kHeadBackground;
  return p;
}

}  // namespace

TEST_CASE("on a thin-layered head at 3 mm the rules overstate skull and CSF, and balancing takes every tissue back "
          "within 1% of its voxels and keeps the rules", "[balance]") {
  const LabelVolume fine = thin_layered_head();
  const std::array<int, 3> steps{3, 3, 3};
  LabelVolume grid = mesh::downsample_labels(fine, steps);
  const HeadTopologyReport tr = enforce_head_topology(grid);
  REQUIRE(tr.forbidden_after.empty());
  REQUIRE(violations(grid, true) == 0);
  const double before = worst_percent(grid, fine);
  CHECK(before > 15);  // what the rules' one-cell layers do here (the test would not test anything otherwise)

  const LabelVolume topo = grid;
  const mesh::BalanceLabelVolumesReport r = mesh::balance_label_volumes(grid, fine, steps, head_rules(true));
  CHECK(r.flips > 0);
  CHECK(r.worst_before_percent == Approx(before));
  CHECK(r.worst_after_percent == Approx(worst_percent(grid, fine)));
  CHECK(worst_percent(grid, fine) < 1.0);
  CHECK(violations(grid, true) == 0);  // the rules that held still hold, also at the border
  // The report's volumes are the grids' own.
  const auto after = volumes(grid), was = volumes(topo), src = volumes(fine);
  for (const auto& t : r.labels) {
    CHECK(t.after == Approx(after.count(t.label) ? after.at(t.label) : 0.0));
    CHECK(t.before == Approx(was.count(t.label) ? was.at(t.label) : 0.0));
    CHECK(t.source_volume == Approx(src.count(t.label) ? src.at(t.label) : 0.0));
  }
  // Relabelling follows the fine labels where it can: the share of fine voxels in a coarse voxel of their
  // own label drops little (volume moves from where the rules thickened a layer to where it is thick), and
  // most flips go to a label some fine voxel of their block has.
  CHECK(r.agreement_after > r.agreement_before - 0.02);
  CHECK(r.unsupported < r.flips / 2);

  SECTION("deterministic") {
    LabelVolume again = topo;
    mesh::balance_label_volumes(again, fine, steps, head_rules(true));
    CHECK(again.data == grid.data);
  }
}

TEST_CASE("balancing with openings allowed keeps the smaller rule set, and with no rules every label ends "
          "within half a coarse voxel of its source", "[balance]") {
  const LabelVolume fine = thin_layered_head();
  const std::array<int, 3> steps{3, 3, 3};
  LabelVolume grid = mesh::downsample_labels(fine, steps);
  HeadTopologyParams tp;
  tp.allow_openings = true;
  enforce_head_topology(grid, tp);
  REQUIRE(violations(grid, false) == 0);
  const auto r = mesh::balance_label_volumes(grid, fine, steps, head_rules(false));
  CHECK(violations(grid, false) == 0);
  CHECK(r.worst_after_percent < 1.0);

  // No rules: labels trade coarse voxels freely at their interfaces and end within half a coarse voxel
  // of their source (27 mm³ here), the background (the sink) taking the border's extra.
  LabelVolume free = mesh::downsample_labels(fine, steps, false);
  mesh::BalanceLabelVolumesParams none;
  none.sink = kHeadBackground;
  const auto rf = mesh::balance_label_volumes(free, fine, steps, none);
  CHECK(rf.short_labels.empty());
  const auto fv = volumes(free), sv = volumes(fine);
  for (const auto& [l, v] : sv)
    if (l != kHeadBackground) CHECK(std::abs(fv.at(l) - v) <= 13.5 + 1e-9);  // background keeps the border's extra
}

TEST_CASE("a CSF layer thinner than a cell everywhere: pushes move the skull out, GM gets its volume back", "[balance]") {
  // 1.5–2.5 mm of CSF all round under a 6.5–9.5 mm skull: the rules' one-cell CSF shell is taken from grey
  // matter, and no CSF cell may turn grey (each touches the skull), so no chain reaches grey matter;
  // pushes move the shell out into the skull, which takes its volume back from the scalp and the
  // background. The CSF keeps the shell's volume (one cell is the least the rules allow).
  const LabelVolume fine = thin_layered_head(2, 0.5, 8, 1.5);
  const std::array<int, 3> steps{3, 3, 3};
  LabelVolume grid = mesh::downsample_labels(fine, steps);
  enforce_head_topology(grid);
  const LabelVolume topo = grid;
  const auto r = mesh::balance_label_volumes(grid, fine, steps, head_rules(true));
  CHECK(violations(grid, true) == 0);
  CHECK(r.pushes > 0);
  LabelVolume again = topo;  // deterministic, pushes included
  CHECK(mesh::balance_label_volumes(again, fine, steps, head_rules(true)).pushes == r.pushes);
  CHECK(again.data == grid.data);
  CHECK(r.short_labels.empty());
  for (const auto& t : r.labels) {
    CAPTURE(t.label, t.source_volume, t.before, t.after);
    if (t.label == kHeadGm) CHECK(t.before < 0.5 * t.source_volume);  // what the shell cost (else nothing was tested)
    if (t.label == kHeadCsf) CHECK(t.after > t.source_volume);
    else if (t.label != kHeadBackground) CHECK(std::abs(t.after - t.source_volume) <= 13.5 + 1e-9);
  }
  // Every layer outside grey matter moved out by about a cell: the fine voxels in a coarse voxel of their
  // own label drop by 4–5 points here (a real CT's grid gains: the volume it takes back is GM's own).
  CHECK(r.agreement_after > r.agreement_before - 0.05);

  SECTION("under a skull of 3–6 mm (one cell thick in places) pushes still give grey matter part of it back") {
    const LabelVolume thin = thin_layered_head(2, 0.5);
    LabelVolume g2 = mesh::downsample_labels(thin, steps);
    enforce_head_topology(g2);
    const auto r2 = mesh::balance_label_volumes(g2, thin, steps, head_rules(true));
    CHECK(violations(g2, true) == 0);
    CHECK(r2.pushes > 0);
    for (const auto& t : r2.labels)
      if (t.label == kHeadGm) CHECK(t.after > t.before + 100 * 27);
  }
}

TEST_CASE("thin CSF under a skull one cell thick: the rules win, the report names GM left short", "[balance]") {
  // Skull 1.5–2.5 mm: each skull cell next to the CSF shell also touches the scalp, so it may not become
  // CSF, and no push is possible.
  const LabelVolume fine = thin_layered_head(2, 0.5, 2, 0.5);
  const std::array<int, 3> steps{3, 3, 3};
  LabelVolume grid = mesh::downsample_labels(fine, steps);
  enforce_head_topology(grid);
  const auto r = mesh::balance_label_volumes(grid, fine, steps, head_rules(true));
  CHECK(violations(grid, true) == 0);
  CHECK(std::find(r.short_labels.begin(), r.short_labels.end(), kHeadGm) != r.short_labels.end());
  CHECK(r.worst_after_percent > 5);
  CHECK(r.worst_after_percent < r.worst_before_percent);
}

TEST_CASE("balancing refuses a coarse grid that is not the fine grid by the steps", "[balance]") {
  const LabelVolume fine(Grid::axis_aligned({10, 10, 10}, {1, 1, 1}), 1);
  LabelVolume coarse(Grid::axis_aligned({3, 4, 4}, {3, 3, 3}), 1);
  CHECK_THROWS_AS(mesh::balance_label_volumes(coarse, fine, {3, 3, 3}, {}), Error);
  LabelVolume ok = mesh::downsample_labels(fine, 3);
  const auto r = mesh::balance_label_volumes(ok, fine, {3, 3, 3}, {});
  CHECK(r.flips == 0);  // one label: nothing to trade (the border's extra volume has no one to go to)
  CHECK(r.labels.size() == 1);
}
