// material_contacts: which materials touch which in label volumes (face and full connectivity) and tet
// meshes, the contacts a rule set forbids; enforce_head_topology making a head's layers nested.
#include <catch2/catch.hpp>
#include <hewmesh/core/material_contacts.h>
#include <hewmesh/segment/head_tissues.h>
#include <hewmesh/segment/head_topology.h>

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
