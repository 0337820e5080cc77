// The head run's mesh contacts (pipeline/head_report.h): the head's rules on a mesh with a skull and
// scalp, and without them (a brain-extracted image's brain, whose outside is where the skull was taken
// off) the rules with the outside left out.
#include <catch2/catch.hpp>
#include <hewmesh/mesh/dual_contour_tet.h>
#include <hewmesh/pipeline/head_report.h>
#include <hewmesh/segment/head_tissues.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <string>

using namespace hewmesh;
using namespace hewmesh::segment;

namespace {

// Nested balls on a 24³ grid, labels from the outermost shell in.
TetMesh nested(const std::vector<uint16_t>& shells) {
  LabelVolume l(Grid::axis_aligned({24, 24, 24}, {1, 1, 1}), kHeadBackground);
  for (int64_t z = 0; z < 24; ++z)
    for (int64_t y = 0; y < 24; ++y)
      for (int64_t x = 0; x < 24; ++x) {
        const double r = std::hypot(x - 11.5, y - 11.5, z - 11.5);
        for (std::size_t i = 0; i < shells.size(); ++i)
          if (r < 10.5 - 2.5 * static_cast<double>(i)) l.at(x, y, z) = shells[i];
      }
  return mesh::dual_contour_tet(l);
}

bool names(const nlohmann::json& list, const std::string& a, const std::string& b) {
  for (const auto& c : list)
    if (c["a"] == a && c["b"] == b) return true;
  return false;
}

}  // namespace

TEST_CASE("head mesh contacts: the rules with the outside hold on a head, not on a brain without skull or scalp", "[pipeline]") {
  // A brain only (CSF, GM, WM): CSF and GM on the outside are no forbidden contact.
  const TetMesh brain = nested({kHeadCsf, kHeadGm, kHeadWm});
  const nlohmann::json b = pipeline::mesh_contacts_json(&brain, nullptr, false);
  CHECK(names(b["tet"]["contacts"], "CSF", "outside"));
  CHECK(b["tet"]["forbidden"].empty());
  CHECK(b["tet"]["outside_rules"] == false);
  CHECK_FALSE(b.contains("hex"));

  // A skull round CSF and GM, no scalp: the outside's rules apply and the skull may face the outside.
  const TetMesh open = nested({kHeadSkull, kHeadCsf, kHeadGm});
  const nlohmann::json o = pipeline::mesh_contacts_json(&open, nullptr, false);
  CHECK(o["tet"]["outside_rules"] == true);
  CHECK(names(o["tet"]["forbidden"], "skull", "outside") == false);  // the skull may face the outside
  CHECK(o["tet"]["forbidden"].empty());

  // GM against the scalp is forbidden with or without the outside's rules.
  const TetMesh bad = nested({kHeadScalp, kHeadGm});
  const nlohmann::json g = pipeline::mesh_contacts_json(&bad, nullptr, false);
  CHECK(g["tet"]["outside_rules"] == true);
  CHECK(names(g["tet"]["forbidden"], "scalp", "GM"));
}
