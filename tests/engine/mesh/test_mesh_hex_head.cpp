// Hex meshes of a generated head with one-voxel layers: the repair of non-manifold voxels must not
// make tissues touch that the head's rules keep apart.
#include <catch2/catch.hpp>

#include <hewmesh/core/material_contacts.h>
#include <hewmesh/mesh/dual_contour_hex.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/segment/head_tissues.h>
#include <hewmesh/segment/head_topology.h>

#include <cmath>
#include <random>

using namespace hewmesh;

namespace {

// Nested spheres WM, GM, CSF, skull, scalp on a 30³ grid of 1 mm voxels, the CSF and the skull one
// voxel thick, then a fraction of the voxels (drawn by seed) copying a random face neighbour's label,
// and the head rules enforced (as the pipeline does on its meshing grid): ragged thin layers, full of
// the non-manifold spots that the hex repair relabels.
LabelVolume ragged_head(uint32_t seed) {
  using namespace segment;
  const int64_t n = 30;
  LabelVolume l(Grid::axis_aligned({n, n, n}, {1, 1, 1}), kHeadBackground);
  for (int64_t z = 0; z < n; ++z)
    for (int64_t y = 0; y < n; ++y)
      for (int64_t x = 0; x < n; ++x) {
        const double r = std::sqrt((x - 14.6) * (x - 14.6) + (y - 15.2) * (y - 15.2) + (z - 14.9) * (z - 14.9));
        uint16_t v = kHeadBackground;
        if (r < 13.5) v = kHeadScalp;
        if (r < 11.5) v = kHeadSkull;
        if (r < 10.5) v = kHeadCsf;
        if (r < 9.5) v = kHeadGm;
        if (r < 6) v = kHeadWm;
        l.at(x, y, z) = v;
      }
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const double fraction = 0.1 + 0.3 * u(rng);
  const LabelVolume in = l;
  for (int64_t z = 1; z + 1 < n; ++z)
    for (int64_t y = 1; y + 1 < n; ++y)
      for (int64_t x = 1; x + 1 < n; ++x) {
        if (u(rng) > fraction) continue;
        const int a = static_cast<int>(u(rng) * 6);
        int64_t d[3] = {0, 0, 0};
        d[a / 2] = a % 2 ? 1 : -1;
        l.at(x, y, z) = in.at(x + d[0], y + d[1], z + d[2]);
      }
  enforce_head_topology(l);
  return l;
}

}  // namespace

TEST_CASE("hex repair keeps the head's forbidden pairs apart", "[mesh_hex][head]") {
  const auto rules = segment::head_forbidden_contacts(false);
  int64_t unconstrained_bad = 0;
  for (uint32_t seed : {26u, 38u, 40u, 52u}) {
    INFO("seed " << seed);
    const LabelVolume labels = ragged_head(seed);
    REQUIRE(segment::head_forbidden_face_contacts(labels, false).empty());
    // Without the rules the repair brings scalp and CSF face to face on these heads.
    unconstrained_bad += static_cast<int64_t>(segment::head_forbidden_face_contacts(mesh::repair_hex_labels(labels), false).size());
    mesh::DualContourHexParams cp;
    cp.forbidden = rules;
    mesh::DualContourHexReport cr;
    const LabelVolume repaired = mesh::repair_hex_labels(labels, cp, &cr);
    CHECK(cr.repaired_voxels > 0);
    CHECK(segment::head_forbidden_face_contacts(repaired, false).empty());
    // The whole hex pipeline (pillowing, the move, the optimisation) on them: no forbidden interface face.
    mesh::MeshHexParams p;
    p.contour.forbidden = rules;
    mesh::MeshHexReport r;
    const HexMesh m = mesh::mesh_hex(labels, p, &r);
    CHECK(core::forbidden_contacts(core::material_contacts(m), rules).empty());
    CHECK(r.quality.inverted == 0);
    CHECK(r.contour.forbidden_fallbacks == 0);
  }
  CHECK(unconstrained_bad > 0);
}
