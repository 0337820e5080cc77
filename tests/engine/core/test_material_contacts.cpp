// material_contacts: which materials touch which in label volumes (face and full connectivity) and tet
// meshes, the contacts a rule set forbids; enforce_head_topology making a head's layers nested.
#include <catch2/catch.hpp>
#include <hewmesh/core/material_contacts.h>
#include <hewmesh/segment/head_tissues.h>
#include <hewmesh/segment/head_topology.h>
#include <hewmesh/mesh/dual_contour_tet.h>

#include <cmath>

using namespace hewmesh;

namespace {

int64_t count_of(const std::vector<core::MaterialContact>& cs, uint32_t a, uint32_t b) {
  for (const auto& c : cs)
    if (c.a == a && c.b == b) return c.count;
  return 0;
}

}  // namespace

TEST_CASE("label_contacts counts face pairs, and with full connectivity edge and corner pairs too", "[core][contacts]") {
  LabelVolume l(Grid::axis_aligned({2, 2, 1}, {1, 1, 1}), 0);
  l.at(0, 0, 0) = 1;
  l.at(1, 1, 0) = 2;  // 1 and 2 touch at an edge only
  const auto face = core::label_contacts(l, core::ContactConnectivity::Face);
  CHECK(count_of(face, 0, 1) == 2);
  CHECK(count_of(face, 0, 2) == 2);
  CHECK(count_of(face, 1, 2) == 0);
  const auto full = core::label_contacts(l, core::ContactConnectivity::Full);
  CHECK(count_of(full, 1, 2) == 1);
  const std::vector<core::MaterialPair> rules = {{2, 1}};
  CHECK(core::forbidden_contacts(face, rules).empty());
  REQUIRE(core::forbidden_contacts(full, rules).size() == 1);
  CHECK(core::forbidden_contacts(full, rules)[0].a == 1);
}

TEST_CASE("material_contacts of a tet mesh: interface faces and the boundary as outside", "[core][contacts]") {
  TetMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  m.tets = {{0, 1, 2, 3}, {1, 2, 3, 4}};
  m.materials = {3, 5};
  const auto cs = core::material_contacts(m);
  CHECK(count_of(cs, 3, 5) == 1);
  CHECK(count_of(cs, 3, core::kMeshOutside) == 3);
  CHECK(count_of(cs, 5, core::kMeshOutside) == 3);
}

TEST_CASE("enforce_head_topology: brain off the skull, the skull closed over the CSF", "[core][contacts][head]") {
  using namespace segment;
  // A row of tissues x = 0..9 repeated over a 10x5x5 block: scalp, skull, GM, WM, ..., CSF, scalp.
  LabelVolume l(Grid::axis_aligned({10, 5, 5}, {1, 1, 1}), kHeadScalp);
  const uint16_t row[10] = {kHeadScalp, kHeadSkull, kHeadGm, kHeadWm, kHeadWm, kHeadWm, kHeadGm, kHeadCsf, kHeadScalp, kHeadScalp};
  for (int64_t z = 0; z < 5; ++z)
    for (int64_t y = 0; y < 5; ++y)
      for (int64_t x = 0; x < 10; ++x) l.at(x, y, z) = row[x];
  const HeadTopologyReport r = enforce_head_topology(l);
  CHECK_FALSE(r.forbidden_before.empty());
  CHECK(r.forbidden_after.empty());
  CHECK(l.at(2, 2, 2) == kHeadCsf);    // GM against the skull gave way to CSF
  CHECK(l.at(8, 2, 2) == kHeadSkull);  // scalp against the CSF became skull
  CHECK(core::forbidden_contacts(core::label_contacts(l, core::ContactConnectivity::Full), head_forbidden_contacts()).empty());
  LabelVolume open = LabelVolume(l.grid, kHeadScalp);
  for (int64_t z = 0; z < 5; ++z)
    for (int64_t y = 0; y < 5; ++y)
      for (int64_t x = 0; x < 10; ++x) open.at(x, y, z) = row[x];
  HeadTopologyParams allow;
  allow.allow_openings = true;
  enforce_head_topology(open, allow);
  CHECK(open.at(8, 2, 2) == kHeadScalp);  // openings allowed: the CSF may meet the scalp
}

TEST_CASE("enforce_head_topology: a head cut by the grid's border is closed by skull over the cut", "[core][contacts][head]") {
  using namespace segment;
  // A head cut at the neck: nested balls (scalp > skull > CSF > GM > WM) centred in a 16x16x16 grid, with a
  // spinal canal (CSF round a GM cord) running from the brain down through the bottom slice z = 0.
  auto make = [] {
    LabelVolume l(Grid::axis_aligned({16, 16, 16}, {1, 1, 1}), kHeadBackground);
    for (int64_t z = 0; z < 16; ++z)
      for (int64_t y = 0; y < 16; ++y)
        for (int64_t x = 0; x < 16; ++x) {
          const double r = std::sqrt((x - 7.5) * (x - 7.5) + (y - 7.5) * (y - 7.5) + (z - 9.5) * (z - 9.5));
          const double c = std::sqrt((x - 7.5) * (x - 7.5) + (y - 7.5) * (y - 7.5));
          uint16_t v = r < 3 ? kHeadWm : r < 4 ? kHeadGm : r < 5 ? kHeadCsf : r < 6 ? kHeadSkull : r < 7.5 ? kHeadScalp : kHeadBackground;
          if (z < 10 && c < 4.5 && v == kHeadBackground) v = kHeadScalp;  // the neck
          if (z < 10 && c < 1) v = kHeadGm;                               // the cord
          else if (z < 10 && c < 2) v = kHeadCsf;                         // the canal
          l.at(x, y, z) = v;
        }
    return l;
  };
  LabelVolume l = make();
  int64_t on_border = 0;
  for (int64_t y = 0; y < 16; ++y)
    for (int64_t x = 0; x < 16; ++x) on_border += l.at(x, y, 0) == kHeadCsf || l.at(x, y, 0) == kHeadGm;
  REQUIRE(on_border > 0);
  const HeadTopologyReport r = enforce_head_topology(l);
  CHECK(r.border_to_skull == on_border);
  CHECK(r.icv_border_voxels == 0);
  CHECK(r.forbidden_after.empty());
  CHECK(r.skull_closed);
  for (int64_t y = 0; y < 16; ++y)
    for (int64_t x = 0; x < 16; ++x) {
      const uint16_t v = l.at(x, y, 0);
      CHECK((v != kHeadCsf && v != kHeadGm && v != kHeadWm));
    }
  // The mesh of the labels has no CSF, GM or WM face on its outer boundary (what check --forbid head tests).
  const TetMesh m = mesh::dual_contour_tet(l);
  for (const auto& c : core::material_contacts(m))
    if (c.b == core::kMeshOutside) CHECK((c.a != kHeadCsf && c.a != kHeadGm && c.a != kHeadWm));
  // Openings allowed: the cut stays open.
  LabelVolume open = make();
  HeadTopologyParams allow;
  allow.allow_openings = true;
  const HeadTopologyReport ro = enforce_head_topology(open, allow);
  CHECK(ro.border_to_skull == 0);
  CHECK(ro.icv_border_voxels > 0);
}
