// GHO-smoothed hex meshing (flow/smooth_hex_interfaces.h: mesh_hex_smoothed): the pillowed voxel
// interfaces' vertices go to their flow positions through the quality-gated move, so a thin (2-voxel)
// shell keeps the hex issue's bounds while its interfaces get smoother.
#include <catch2/catch.hpp>
#include <hewmesh/flow/gho_flow.h>
#include <hewmesh/flow/smooth_hex_interfaces.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/core/check_hex_mesh.h>
#include <hewmesh/mesh/downsample_labels.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/core/hex_quality.h>

#include <cmath>
#include <map>

#include "hex_shapes.h"
#include "head_shapes.h"
#include <hewmesh/core/material_contacts.h>
#include <test_support.h>

using namespace hewmesh;

namespace {

// Three nested materials: a core (3, r < 5.5), a middle shell (2, to 9.5) and a 2-voxel outer shell
// (1, to 11.5), off-centre so that the voxel surfaces are irregular.
LabelVolume shells(int64_t n) {
  LabelVolume v = test::label_grid(n, n, n);
  const double c = 0.5 * static_cast<double>(n - 1) + 0.3;
  for (int64_t z = 0; z < n; ++z)
    for (int64_t y = 0; y < n; ++y)
      for (int64_t x = 0; x < n; ++x) {
        const double r = std::sqrt((x - c) * (x - c) + (y - c + 0.2) * (y - c + 0.2) + (z - c) * (z - c));
        v.at(x, y, z) = r < 5.5 ? 3 : r < 9.5 ? 2 : r < 11.5 ? 1 : 0;
      }
  return v;
}

flow::SurfaceFlowFn cpu_flow() {
  return [](SurfaceMesh& s, const flow::GhoFlowParams& p, const Progress& pr) { return flow::smooth_surface(s, p, pr); };
}

// Voxel count per label (the voxels are unit cubes in these tests).
std::map<uint16_t, double> voxel_volumes(const LabelVolume& labels) {
  std::map<uint16_t, double> v;
  for (uint16_t l : labels.data) v[l] += 1.0;
  return v;
}

// The hex issue's bounds: no inverted hex, SJ min >= 0.3, condition number <= 10, a valid mesh, every
// material within 2% of its voxel volume.
void check_hex_bounds(const HexMesh& m, const core::HexQualityReport& q, const std::map<uint16_t, double>& voxels) {
  CHECK(q.inverted == 0);
  CHECK(q.scaled_jacobian_min >= 0.3);
  CHECK(q.condition_max <= 10);
  CHECK(core::check_hex_mesh(m).ok());
  for (const auto& mv : q.materials) {
    const double v = voxels.count(mv.material) ? voxels.at(mv.material) : 0.0;
    INFO("material " << mv.material << " volume " << mv.volume << " voxels " << v);
    CHECK(std::abs(mv.volume - v) <= 0.02 * v);
  }
}

}  // namespace

// No inverted hex, SJ min >= 0.3, condition number <= 10, volumes within 2%, interfaces smoother.
TEST_CASE("GHO-smoothed hex meshing of shells with a 2-voxel layer keeps the hex bounds", "[mesh_hex_smoothed]") {
  const LabelVolume labels = shells(28);
  const auto voxels = voxel_volumes(labels);
  flow::SmoothHexInterfacesParams sp;  // gho, 100 steps, dt 0.02
  mesh::MeshHexReport mr;
  flow::SmoothHexInterfacesReport sr;
  const HexMesh m = flow::mesh_hex_smoothed(labels, {}, sp, cpu_flow(), &mr, &sr);
  const auto& q = mr.quality;
  INFO("SJ min " << q.scaled_jacobian_min << " cond max " << q.condition_max << " angle " << sr.interface_angle_before << " -> "
                 << sr.interface_angle_flow << " (flow) -> " << sr.interface_angle_after << ", moved rms " << sr.moved_rms
                 << " gap rms " << sr.target_gap_rms << " flow rms " << sr.surface.rms_displacement);
  CHECK(sr.surface.steps == 100);
  CHECK(sr.inverted == 0);
  check_hex_bounds(m, q, voxels);
  // Smoothed: the interfaces moved most of the way to the flow's surface and their mean angle between
  // adjacent triangles fell most of the way from the voxels' to the flow's.
  CHECK(sr.surface.rms_displacement > 0.2);
  CHECK(sr.moved_rms > 0.6 * sr.surface.rms_displacement);
  CHECK(sr.target_gap_rms < 0.4 * sr.surface.rms_displacement);
  CHECK(sr.interface_angle_flow < 0.7 * sr.interface_angle_before);
  CHECK(sr.interface_angle_after - sr.interface_angle_flow < 0.3 * (sr.interface_angle_before - sr.interface_angle_flow));
}

TEST_CASE("moving in rounds ends closer to the flow's surface than one move", "[mesh_hex_smoothed]") {
  const LabelVolume labels = shells(28);
  flow::SmoothHexInterfacesParams sp;
  sp.flow.steps = 50;
  mesh::MeshHexParams one;
  one.move_rounds = 1;
  one.optimize = false;
  flow::SmoothHexInterfacesReport r1, r4;
  mesh::MeshHexReport m1, m4;
  // move_rounds 1 is taken as "the default" (4) by mesh_hex_smoothed, so call mesh_hex with the targets.
  flow::HexFlowTargetsReport fr;
  one.interface_targets = [&](const HexMesh& h, std::vector<Eigen::Vector3d>& t, const Progress& pr) {
    flow::hex_flow_targets(h, sp.flow, cpu_flow(), t, &fr, pr);
  };
  const HexMesh a = mesh::mesh_hex(labels, one, &m1);
  mesh::MeshHexParams four = one;
  four.move_rounds = 4;
  const HexMesh b = mesh::mesh_hex(labels, four, &m4);
  INFO("gap rms 1 round " << m1.target_gap_rms << ", 4 rounds " << m4.target_gap_rms);
  CHECK(m1.targeted_vertices == m4.targeted_vertices);
  CHECK(m1.targeted_vertices > 0);
  CHECK(m4.target_gap_rms < 0.8 * m1.target_gap_rms);
  CHECK(m1.quality.inverted == 0);
  CHECK(m4.quality.inverted == 0);
}

// The gated move in smooth_hex_interfaces: the same bounds on a finished (pillowed, moved, optimised) mesh.
TEST_CASE("GHO smoothing of a finished hex mesh of thin shells keeps the hex bounds", "[mesh_hex_smoothed]") {
  const LabelVolume labels = shells(28);
  const auto voxels = voxel_volumes(labels);
  HexMesh m = mesh::mesh_hex(labels);
  const auto hexes = m.hexes;
  flow::SmoothHexInterfacesParams sp;
  const flow::SmoothHexInterfacesReport r = flow::smooth_hex_interfaces(m, sp);
  const auto q = core::measure_hex_quality(m);
  INFO("SJ min " << q.scaled_jacobian_min << " cond max " << q.condition_max << " angle " << r.interface_angle_before << " -> "
                 << r.interface_angle_flow << " (flow) -> " << r.interface_angle_after << ", moved rms " << r.moved_rms
                 << " gap rms " << r.target_gap_rms << " volume change " << r.max_relative_volume_change());
  CHECK(m.hexes == hexes);
  CHECK(r.inverted == 0);
  check_hex_bounds(m, q, voxels);
  CHECK(r.max_relative_volume_change() <= 0.01);
  CHECK(r.moved_rms > 0.5 * r.surface.rms_displacement);
  CHECK(r.interface_angle_after < 0.5 * r.interface_angle_before);
}

// On real data the old way (move every interface vertex to the flow's position, then repair) ends at SJ
// min 0.24 / condition 13.9 on ch2bet at 3 mm: the thin pillowed layers. BrainWeb crisp phantom
// (CSF 1, GM 2+8, WM 3) at mesh step 3, about 7 s.
TEST_CASE("GHO-smoothed hex mesh of the BrainWeb phantom at 3 mm keeps the hex bounds", "[mesh_hex_smoothed][brainweb]") {
  const auto file = test::shared_data_file("brainweb/phantom_1.0mm_normal_crisp.rawb.gz");
  if (file.empty()) HEWMESH_SKIP("../shared/data/brainweb/phantom_1.0mm_normal_crisp.rawb.gz not found");
  io::ReadOptions ro;
  ro.raw.dims = std::array<int64_t, 3>{181, 217, 181};
  LabelVolume fine = io::read_labels(file, ro);
  for (auto& x : fine.data) x = x == 1 ? 1 : (x == 2 || x == 8) ? 2 : x == 3 ? 3 : 0;
  const auto voxels = voxel_volumes(fine);
  const LabelVolume labels = mesh::downsample_labels(fine, 3);
  mesh::MeshHexReport mr;
  flow::SmoothHexInterfacesReport sr;
  const HexMesh m = flow::mesh_hex_smoothed(labels, {}, flow::SmoothHexInterfacesParams{}, cpu_flow(), &mr, &sr);
  const auto& q = mr.quality;
  INFO("SJ min " << q.scaled_jacobian_min << " cond max " << q.condition_max << " angle " << sr.interface_angle_before << " -> "
                 << sr.interface_angle_flow << " -> " << sr.interface_angle_after << ", gap rms " << sr.target_gap_rms);
  check_hex_bounds(m, q, voxels);
  CHECK(sr.interface_angle_after < 0.65 * sr.interface_angle_before);
  CHECK(sr.target_gap_rms < 0.3 * sr.surface.rms_displacement);
}

TEST_CASE("GHO-smoothed hex meshes of ragged heads end with every tissue within 1% of its voxels",
          "[mesh_hex_smoothed][head]") {
  // One-voxel CSF and skull, ragged: the repair of non-manifold voxels under the head's contact rules
  // cannot give every voxel back, and the gated move and the optimisation drift a little more; the final
  // restoration (restore_voxel_volumes) takes each tissue back to its voxels under the quality gate.
  double worst_without = 0, worst_with = 0;
  for (uint32_t seed : {26u, 38u, 40u, 52u}) {
    INFO("seed " << seed);
    const LabelVolume labels = test::ragged_head(seed);
    const auto voxels = voxel_volumes(labels);
    mesh::MeshHexParams p;
    p.contour.forbidden = segment::head_forbidden_contacts(false);
    for (bool restore : {false, true}) {
      flow::SmoothHexInterfacesParams sp;
      sp.flow.steps = 50;
      sp.restore_voxel_volumes = restore;
      mesh::MeshHexReport mr;
      flow::SmoothHexInterfacesReport sr;
      const HexMesh m = flow::mesh_hex_smoothed(labels, p, sp, cpu_flow(), &mr, &sr);
      const auto q = core::measure_hex_quality(m);
      CHECK(q.inverted == 0);
      CHECK(q.scaled_jacobian_min >= 0.3 - 1e-9);
      CHECK(q.condition_max <= 10 + 1e-9);
      CHECK(core::check_hex_mesh(m).ok());
      CHECK(core::forbidden_contacts(core::material_contacts(m), p.contour.forbidden).empty());
      double worst = 0;
      for (const auto& mv : q.materials) {
        const double v = voxels.count(mv.material) ? voxels.at(mv.material) : 0.0;
        worst = std::max(worst, std::abs(mv.volume - v) / v);
      }
      INFO("restore " << restore << " worst volume deviation " << worst << ", restoring moves " << sr.volume_restored);
      if (restore) {
        CHECK(worst <= 0.01);
        CHECK(sr.volume_restored > 0);
      }
      (restore ? worst_with : worst_without) = std::max(restore ? worst_with : worst_without, worst);
    }
  }
  INFO("worst deviation without " << worst_without << ", with " << worst_with);
  CHECK(worst_with < 0.5 * worst_without);
}

TEST_CASE("GHO-smoothed hex meshes of ragged heads reach volume targets other than their voxels'",
          "[mesh_hex_smoothed][head]") {
  // run --head gives the hex flow the segmentation's volumes when the meshing grid's differ: the flow's
  // correction and the final restoration aim at them (CSF 5% below its voxels here, the skull given it).
  for (uint32_t seed : {26u, 40u}) {
    INFO("seed " << seed);
    const LabelVolume labels = test::ragged_head(seed);
    const auto voxels = voxel_volumes(labels);
    mesh::MeshHexParams p;
    p.contour.forbidden = segment::head_forbidden_contacts(false);
    flow::SmoothHexInterfacesParams sp;
    sp.flow.steps = 50;
    const double csf = voxels.at(segment::kHeadCsf);
    sp.flow.target_volumes = {{segment::kHeadCsf, 0.95 * csf}, {segment::kHeadSkull, voxels.at(segment::kHeadSkull) + 0.05 * csf}};
    mesh::MeshHexReport mr;
    flow::SmoothHexInterfacesReport sr;
    const HexMesh m = flow::mesh_hex_smoothed(labels, p, sp, cpu_flow(), &mr, &sr);
    const auto q = core::measure_hex_quality(m);
    CHECK(q.inverted == 0);
    CHECK(q.scaled_jacobian_min >= 0.3 - 1e-9);
    CHECK(core::check_hex_mesh(m).ok());
    CHECK(core::forbidden_contacts(core::material_contacts(m), p.contour.forbidden).empty());
    for (const auto& mv : q.materials) {
      const auto t = sp.flow.target_volumes.find(mv.material);
      const double want = t != sp.flow.target_volumes.end() ? t->second : voxels.at(mv.material);
      INFO("material " << mv.material << " volume " << mv.volume << " target " << want);
      CHECK(std::abs(mv.volume - want) <= 0.01 * want);
    }
  }
}
