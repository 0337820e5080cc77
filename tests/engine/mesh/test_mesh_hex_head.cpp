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

#include "head_shapes.h"

using namespace hewmesh;


TEST_CASE("hex repair keeps the head's forbidden pairs apart", "[mesh_hex][head]") {
  const auto rules = segment::head_forbidden_contacts(false);
  int64_t unconstrained_bad = 0;
  for (uint32_t seed : {26u, 38u, 40u, 52u}) {
    INFO("seed " << seed);
    const LabelVolume labels = test::ragged_head(seed);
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
