// GHO smoothing of a dual-contoured tet mesh's interfaces (engine/flow/smooth_interfaces): the interior
// follows without inverting a tet, topology is unchanged and material volumes are kept.
#include <catch2/catch.hpp>
#include <hewmesh/flow/smooth_hex_interfaces.h>
#include <hewmesh/flow/smooth_interfaces.h>
#include <hewmesh/mesh/dual_contour_hex.h>
#include <hewmesh/mesh/check_tet_mesh.h>
#include <hewmesh/mesh/dual_contour_tet.h>

#include "flow_shapes.h"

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
  REQUIRE(mesh::check_tet_mesh(m).ok());
  const auto tets = m.tets;
  const InterfaceSurface s = extract_interfaces(m);
  std::size_t interface_faces = 0;
  for (const auto& pr : s.surface.materials) interface_faces += pr[1] != 0;
  CHECK(interface_faces > 0);
  SmoothInterfacesParams p;
  p.flow.flow = FlowKind::Gho;
  const SmoothInterfacesReport r = smooth_interfaces(m, p);
  INFO("volume change " << r.max_relative_volume_change() << ", surface rms displacement "
                        << r.surface.rms_displacement << ", interior moves " << r.interior_moves << " rejected "
                        << r.interior_rejected << ", pulled back " << r.pulled_back);
  CHECK(r.inverted == 0);
  CHECK(m.tets == tets);
  CHECK(mesh::check_tet_mesh(m).ok());
  REQUIRE(r.volume_after.size() == 2);
  CHECK(r.max_relative_volume_change() < 0.01);
  CHECK(r.surface.rms_displacement > 0.05);
  CHECK(r.interior_moves > 0);
}

TEST_CASE("extracted interface network of a tet mesh encloses each material's tet volume", "[flow]") {
  const TetMesh m = two_material_ball();
  const InterfaceSurface s = extract_interfaces(m);
  const auto surf = material_volumes(s.surface);
  const auto tet = tet_material_volumes(m);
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
  SmoothInterfacesReport before;
  {
    SmoothInterfacesParams none;
    none.flow.flow = FlowKind::None;
    HexMesh copy = m;
    before = smooth_hex_interfaces(copy, none);
  }
  REQUIRE(before.inverted == 0);
  SmoothInterfacesParams p;
  const SmoothInterfacesReport r = smooth_hex_interfaces(m, p);
  INFO("volume change " << r.max_relative_volume_change() << ", surface rms displacement "
                        << r.surface.rms_displacement << ", interior moves " << r.interior_moves << " rejected "
                        << r.interior_rejected << ", pulled back " << r.pulled_back << ", inverted " << r.inverted);
  CHECK(r.inverted == 0);
  CHECK(m.hexes == hexes);
  REQUIRE(r.volume_after.size() == 2);
  CHECK(r.max_relative_volume_change() < 0.01);
  CHECK(r.surface.rms_displacement > 0.05);
}
