// Every real volume in ../shared/data loads with the dims, spacing, geometry and statistics its README
// states (skipped when the folder is absent). The headerless BrainWeb and CT files go through RawOptions.
#include <hewmesh/io/volume_io.h>
#include <hewmesh/io/volume_summary.h>

#include <catch2/catch.hpp>

#include "test_support.h"

using namespace hewmesh;
using namespace hewmesh::test;

namespace {

std::filesystem::path need(const std::string& rel) {
  auto p = shared_data_file(rel);
  return p;
}

void check_spacing(const Grid& g, std::array<double, 3> s, double tol) {
  for (int k = 0; k < 3; ++k) CHECK(std::abs(g.spacing[k] - s[k]) < tol);
}

}  // namespace

TEST_CASE("the BrainWeb crisp phantom loads as raw uint8 181x217x181 with the README's label counts", "[io][shared]") {
  auto f = need("brainweb/phantom_1.0mm_normal_crisp.rawb.gz");
  if (f.empty()) HEWMESH_SKIP("../shared/data/brainweb absent");
  io::ReadOptions o;
  o.raw.dims = std::array<int64_t, 3>{181, 217, 181};
  io::parse_raw_type("uint8", o.raw);
  io::VolumeFileInfo info;
  Volume v = io::read_volume(f, o, &info);
  CHECK(info.format == "raw");
  CHECK(v.grid.dims == std::array<int64_t, 3>{181, 217, 181});
  check_spacing(v.grid, {1, 1, 1}, 1e-12);
  LabelVolume l = io::read_labels(f, o);
  std::array<int64_t, 10> counts{};
  for (uint16_t x : l.data) {
    REQUIRE(x <= 9);
    ++counts[x];
  }
  CHECK(counts == std::array<int64_t, 10>{3001960, 371945, 902912, 674777, 146514, 617482, 726649, 362561, 5987, 298350});
}

TEST_CASE("the BrainWeb 3 mm T1 loads as raw uint8 181x217x60 with 1x1x3 mm voxels and mean 55.62", "[io][shared]") {
  auto f = need("brainweb/t1_icbm_normal_3mm_pn3_rf20.rawb.gz");
  if (f.empty()) HEWMESH_SKIP("../shared/data/brainweb absent");
  io::ReadOptions o;
  o.raw.dims = std::array<int64_t, 3>{181, 217, 60};
  o.raw.spacing = {1, 1, 3};  // .rawb: uint8 by default
  Volume v = io::read_volume(f, o);
  check_spacing(v.grid, {1, 1, 3}, 1e-12);
  auto s = io::summarize(v);
  CHECK(s.min == 0);
  CHECK(s.max == 255);
  CHECK(std::abs(s.mean - 55.62) < 0.005);
}

TEST_CASE("the InVesalius head CT loads as raw int16le 256x256x108 in Hounsfield units", "[io][shared]") {
  auto f = need("ct_invesalius_cranium/cranium_ct_256x256x108_int16le.raw.gz");
  if (f.empty()) HEWMESH_SKIP("../shared/data/ct_invesalius_cranium absent");
  io::ReadOptions o;
  o.raw.dims = std::array<int64_t, 3>{256, 256, 108};
  o.raw.spacing = {0.9570312, 0.9570312, 1.5};
  io::parse_raw_type("int16le", o.raw);
  Volume v = io::read_volume(f, o);
  check_spacing(v.grid, {0.9570312, 0.9570312, 1.5}, 1e-12);
  auto s = io::summarize(v);
  CHECK(s.min == -1024);
  CHECK(s.max == 2986);
  CHECK(s.percentiles[0] == -1024);
  CHECK(s.percentiles[2] == -994);
  CHECK(s.percentiles[4] == 1210);
}

TEST_CASE("the MNI ICBM152 2009a volumes load as NIfTI uint8 197x233x189, 1 mm, RAS, origin (-98,-134,-72)",
          "[io][shared]") {
  const std::pair<const char*, int64_t> files[] = {
      {"mni_icbm152_2009a/mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz", 1886539},
      {"mni_icbm152_2009a/mni_icbm152_gm_tal_nlin_sym_09a_converted.nii.gz", 1961850},
      {"mni_icbm152_2009a/mni_icbm152_wm_tal_nlin_sym_09a_converted.nii.gz", 1679097}};
  if (need(files[0].first).empty()) HEWMESH_SKIP("../shared/data/mni_icbm152_2009a absent");
  for (auto [rel, nonzero] : files) {
    INFO(rel);
    io::VolumeFileInfo info;
    Volume v = io::read_volume(need(rel), {}, &info);
    CHECK(info.format == "nifti1");
    CHECK(info.type == DataType::UInt8);
    CHECK(info.orientation == "RAS");
    CHECK(v.grid.dims == std::array<int64_t, 3>{197, 233, 189});
    check_spacing(v.grid, {1, 1, 1}, 1e-6);
    CHECK(v.grid.to_world(0, 0, 0).isApprox(Eigen::Vector3d(-98, -134, -72)));
    auto s = io::summarize(v);
    CHECK(s.min == 0);
    CHECK(s.max == 255);
    CHECK(s.nonzero == nonzero);
  }
}

TEST_CASE("the nii2mesh volumes load with their oblique sform and pve scl_slope applied", "[io][shared]") {
  const std::pair<const char*, int64_t> files[] = {
      {"nii2mesh/bet.nii.gz", 1517964}, {"nii2mesh/pve_1.nii.gz", 879217}, {"nii2mesh/pve_2.nii.gz", 704351}};
  if (need(files[0].first).empty()) HEWMESH_SKIP("../shared/data/nii2mesh absent");
  for (auto [rel, nonzero] : files) {
    INFO(rel);
    io::VolumeFileInfo info;
    Volume v = io::read_volume(need(rel), {}, &info);
    CHECK(info.type == DataType::UInt8);
    CHECK(info.sform_code == 2);
    CHECK(v.grid.dims == std::array<int64_t, 3>{142, 178, 142});
    check_spacing(v.grid, {1, 1, 1}, 0.1);  // "about 1 mm"
    // Oblique: some off-diagonal entry of the 3x3 part is not zero.
    Eigen::Matrix3d a = v.grid.voxel_to_world.block<3, 3>(0, 0);
    CHECK((a - Eigen::Matrix3d(a.diagonal().asDiagonal())).cwiseAbs().maxCoeff() > 1e-3);
    auto s = io::summarize(v);
    CHECK(s.nonzero == nonzero);
    CHECK(s.min == 0);
    const bool pve = std::string(rel).find("pve") != std::string::npos;
    CHECK(s.max == Approx(pve ? 1.0 : 255.0).epsilon(1e-6));
  }
}

TEST_CASE("the BrainWeb-like simulations load as NIfTI uint8 181x217x181 with an identity affine", "[io][shared]") {
  const char* files[] = {"brainweb_sim/sim_t1_1mm_pn3_rf20.nii.gz", "brainweb_sim/sim_t1_1mm_pn5_rf40.nii.gz",
                         "brainweb_sim/sim_t1_1mm_pn7_rf20.nii.gz", "brainweb_sim/sim_t1_1mm_pn9_rf40.nii.gz"};
  if (need(files[0]).empty()) HEWMESH_SKIP("../shared/data/brainweb_sim absent");
  for (const char* rel : files) {
    INFO(rel);
    io::VolumeFileInfo info;
    Volume v = io::read_volume(need(rel), {}, &info);
    CHECK(info.type == DataType::UInt8);
    CHECK(v.grid.dims == std::array<int64_t, 3>{181, 217, 181});
    CHECK((v.grid.voxel_to_world - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff() < 1e-6);
    // Index for index with the raw phantom, which is read with the same (identity, RAS) frame.
    Grid phantom = Grid::axis_aligned({181, 217, 181}, {1, 1, 1});
    CHECK(v.grid.same_geometry(phantom));
  }
}
