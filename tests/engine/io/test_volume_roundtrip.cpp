// Writing a volume and reading it back gives identical voxels, type and geometry, for every format and
// every voxel type; labels are stored as uint8 or uint16 as their range needs.
#include <hewmesh/io/nifti_io.h>
#include <hewmesh/io/volume_io.h>

#include <catch2/catch.hpp>

#include "test_support.h"
#include "volume_io_fixtures.h"

using namespace hewmesh;
using namespace hewmesh::test;

namespace {

const DataType kAllTypes[] = {DataType::UInt8,  DataType::Int8,  DataType::UInt16,  DataType::Int16,
                              DataType::UInt32, DataType::Int32, DataType::Float32, DataType::Float64};

void check_same(const Volume& a, const Volume& b, double geometry_tol) {
  REQUIRE(b.grid.dims == a.grid.dims);
  REQUIRE(b.data.size() == a.data.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) differ += a.data[i] != b.data[i];
  CHECK(differ == 0);
  CHECK(max_abs_diff(a.grid.voxel_to_world, b.grid.voxel_to_world) < geometry_tol);
  for (int k = 0; k < 3; ++k) CHECK(std::abs(a.grid.spacing[k] - b.grid.spacing[k]) < geometry_tol);
}

}  // namespace

TEST_CASE("every voxel type survives a write and read in every format with its geometry", "[io][roundtrip]") {
  auto dir = scratch_dir("volume_roundtrip");
  // NIfTI-1 stores the sform as float32, so world coordinates agree to ~1e-5 mm there; the text headers
  // of NRRD and MetaImage keep doubles exactly.
  const std::pair<const char*, double> formats[] = {{".nii", 2e-5}, {".nii.gz", 2e-5}, {".nrrd", 1e-12},
                                                    {".nhdr", 1e-12}, {".mha", 1e-12}, {".mhd", 1e-12}};
  for (DataType t : kAllTypes) {
    Volume v = random_volume_of(t, {7, 5, 4}, static_cast<unsigned>(t) + 3);
    for (auto [ext, tol] : formats) {
      DYNAMIC_SECTION(to_string(t) << " as " << ext) {
        auto file = dir / (std::string("v_") + to_string(t) + ext);
        io::write_volume(v, file);
        io::VolumeFileInfo info;
        Volume r = io::read_volume(file, {}, &info);
        CHECK(info.type == t);
        CHECK(r.source_type == t);
        CHECK(info.orientation == io::orientation_codes(v.grid.voxel_to_world));
        check_same(v, r, tol);
      }
    }
  }
}

TEST_CASE("NIfTI-2 and .hdr/.img pairs round-trip like single-file NIfTI-1", "[io][roundtrip]") {
  auto dir = scratch_dir("volume_roundtrip_nifti2");
  for (DataType t : {DataType::Int16, DataType::Float64, DataType::UInt32}) {
    Volume v = random_volume_of(t, {6, 3, 5}, 11);
    for (const char* name : {"a.nii", "a.nii.gz", "pair.hdr", "pairz.hdr.gz"}) {
      for (int version : {1, 2}) {
        DYNAMIC_SECTION(to_string(t) << " NIfTI-" << version << " " << name) {
          auto file = dir / name;
          io::write_nifti(v, file, {version, std::nullopt});
          io::VolumeFileInfo info;
          Volume r = io::read_volume(file, {}, &info);
          CHECK(info.format == (version == 1 ? "nifti1" : "nifti2"));
          CHECK(info.type == t);
          // NIfTI-2 keeps the sform in doubles.
          check_same(v, r, version == 1 ? 2e-5 : 1e-12);
          if (std::string(name).find(".hdr") != std::string::npos) {
            std::string img = (dir / name).string();
            img.replace(img.find(".hdr"), 4, ".img");
            CHECK(std::filesystem::exists(img));
            // Reading through the .img name finds the header too.
            Volume r2 = io::read_volume(img);
            check_same(v, r2, version == 1 ? 2e-5 : 1e-12);
          }
        }
      }
    }
  }
}

TEST_CASE("values that do not fit the source type are written as float32, not clipped", "[io][roundtrip]") {
  auto dir = scratch_dir("volume_roundtrip_float_fallback");
  Volume v = random_volume_of(DataType::UInt8, {4, 4, 4});
  v.data[5] = 300.5f;
  v.data[6] = -2.0f;
  for (const char* ext : {".nii.gz", ".nrrd", ".mha"}) {
    auto file = dir / (std::string("f") + ext);
    io::write_volume(v, file);
    io::VolumeFileInfo info;
    Volume r = io::read_volume(file, {}, &info);
    CHECK(info.type == DataType::Float32);
    check_same(v, r, 2e-5);
  }
}

TEST_CASE("label volumes are stored as uint8 up to 255 and uint16 above, and read back identical", "[io][labels]") {
  auto dir = scratch_dir("labels_roundtrip");
  for (uint16_t max_label : {uint16_t{9}, uint16_t{255}, uint16_t{256}, uint16_t{65535}}) {
    DYNAMIC_SECTION("max label " << max_label) {
      LabelVolume l(oblique_grid({9, 8, 7}));
      l.grid.sform_code = 4;  // MNI: kept in the output
      l.grid.qform_code = 1;
      for (std::size_t i = 0; i < l.data.size(); ++i) l.data[i] = static_cast<uint16_t>(i * 7919 % (max_label + 1u));
      l.data[3] = max_label;
      for (const char* ext : {".nii", ".nii.gz", ".nrrd", ".mha"}) {
        auto file = dir / (std::string("labels") + ext);
        io::write_labels(l, file);
        io::VolumeFileInfo info;
        io::read_volume(file, {}, &info);
        CHECK(info.type == (max_label <= 255 ? DataType::UInt8 : DataType::UInt16));
        if (std::string(ext).find(".nii") == 0) {
          CHECK(info.sform_code == 4);
          CHECK(info.qform_code == 1);
        }
        LabelVolume r = io::read_labels(file);
        CHECK(r.data == l.data);
        CHECK(max_abs_diff(r.grid.voxel_to_world, l.grid.voxel_to_world) < 2e-5);
      }
    }
  }
}

TEST_CASE("NIfTI files that carry only a qform, or no transform, get nibabel's affine", "[io][geometry]") {
  auto dir = scratch_dir("nifti_affine_fallbacks");
  Volume v = random_volume_of(DataType::Int16, {5, 6, 7});
  auto file = dir / "q.nii";
  io::write_nifti(v, file);
  std::string bytes = slurp(file);
  // sform_code (offset 254) = 0: the qform, which for a rotation + scaling is the same transform.
  poke<int16_t>(bytes, 254, 0);
  spit(file, bytes);
  CHECK(max_abs_diff(io::read_volume(file).grid.voxel_to_world, v.grid.voxel_to_world) < 1e-4);
  // qform_code (252) = 0 too: pixdim scaling, x flipped, centred (nibabel's get_base_affine).
  poke<int16_t>(bytes, 252, 0);
  spit(file, bytes);
  Volume r = io::read_volume(file);
  Eigen::Matrix4d expect = Eigen::Matrix4d::Identity();
  expect.diagonal().head<3>() = Eigen::Vector3d(-0.8, 1.1, 2.5);
  expect.block<3, 1>(0, 3) = Eigen::Vector3d(2 * 0.8, -2.5 * 1.1, -3 * 2.5);
  CHECK(max_abs_diff(r.grid.voxel_to_world, expect) < 1e-6);
  CHECK(io::orientation_codes(r.grid.voxel_to_world) == "LAS");
}

TEST_CASE("scl_slope and scl_inter are applied to the stored values", "[io][nifti]") {
  auto dir = scratch_dir("nifti_scaling");
  Volume v = random_volume_of(DataType::UInt8, {4, 3, 2});
  auto file = dir / "s.nii";
  io::write_nifti(v, file);
  std::string bytes = slurp(file);
  poke<float>(bytes, 112, 0.5f);   // scl_slope
  poke<float>(bytes, 116, -10.f);  // scl_inter
  spit(file, bytes);
  io::VolumeFileInfo info;
  Volume r = io::read_volume(file, {}, &info);
  CHECK(info.type == DataType::UInt8);
  CHECK(r.source_type == DataType::Float32);
  for (std::size_t i = 0; i < v.data.size(); ++i) REQUIRE(r.data[i] == v.data[i] * 0.5f - 10.f);
}

TEST_CASE("a 4D NIfTI is refused unless --volume picks one of its volumes", "[io][nifti]") {
  auto dir = scratch_dir("nifti_4d");
  Volume a = random_volume_of(DataType::Int16, {4, 3, 2}, 1), b = random_volume_of(DataType::Int16, {4, 3, 2}, 2);
  auto file = dir / "t.nii";
  io::write_nifti(a, file);
  std::string bytes = slurp(file);
  poke<int16_t>(bytes, 40, 4);  // dim[0]
  poke<int16_t>(bytes, 48, 2);  // dim[4]
  for (float x : b.data) {
    int16_t s = static_cast<int16_t>(x);
    bytes.append(reinterpret_cast<const char*>(&s), 2);
  }
  spit(file, bytes);
  try {
    io::read_volume(file);
    FAIL("a 4D file without --volume was accepted");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::InvalidInput);
    CHECK_THAT(e.what(), Catch::Contains("4D image with 2 volumes") && Catch::Contains("--volume"));
  }
  io::ReadOptions o;
  o.volume_index = 1;
  io::VolumeFileInfo info;
  Volume r = io::read_volume(file, o, &info);
  CHECK(info.volumes == 2);
  CHECK(r.data == b.data);
  o.volume_index = 2;
  CHECK_THROWS_WITH(io::read_volume(file, o), Catch::Contains("--volume 2 is out of range"));
}

TEST_CASE("headerless raw volumes read with the given dims, type, byte order and spacing", "[io][raw]") {
  auto dir = scratch_dir("raw_read");
  const std::array<int64_t, 3> dims{5, 4, 3};
  std::string le, be;
  for (int i = 0; i < 60; ++i) {
    int16_t v = static_cast<int16_t>(i * 997 - 30000);
    uint16_t u = static_cast<uint16_t>(v);
    le.push_back(static_cast<char>(u & 0xff));
    le.push_back(static_cast<char>(u >> 8));
    be.push_back(static_cast<char>(u >> 8));
    be.push_back(static_cast<char>(u & 0xff));
  }
  spit(dir / "le.raw", le);
  spit(dir / "be.raws", be);
  io::ReadOptions o;
  o.raw.dims = dims;
  o.raw.spacing = {0.5, 0.5, 2};
  io::parse_raw_type("int16le", o.raw);
  Volume a = io::read_volume(dir / "le.raw", o);
  io::parse_raw_type("int16be", o.raw);
  Volume b = io::read_volume(dir / "be.raws", o);
  REQUIRE(a.data.size() == 60);
  CHECK(a.data == b.data);
  CHECK(a.data[7] == 7 * 997 - 30000);
  CHECK(a.at(4, 3, 2) == 59 * 997 - 30000);
  CHECK(a.grid.spacing == std::array<double, 3>{0.5, 0.5, 2});
  CHECK(a.grid.to_world(1, 1, 1).isApprox(Eigen::Vector3d(0.5, 0.5, 2)));
  CHECK(a.source_type == DataType::Int16);
}

TEST_CASE("raw --type and --dims values are parsed strictly", "[io][raw]") {
  io::RawOptions o;
  io::parse_raw_type("uint16be", o);
  CHECK((o.type == DataType::UInt16 && o.big_endian));
  io::parse_raw_type("float32", o);
  CHECK((o.type == DataType::Float32 && !o.big_endian));
  CHECK_THROWS_WITH(io::parse_raw_type("int64le", o), Catch::Contains("expected one of uint8, int8, uint16le"));
  CHECK(io::parse_dims("181,217,181") == std::array<int64_t, 3>{181, 217, 181});
  CHECK_THROWS_WITH(io::parse_dims("181,217"), Catch::Contains("expected three integers >= 1"));
  CHECK_THROWS_WITH(io::parse_dims("0,1,1"), Catch::Contains("expected three integers >= 1"));
  CHECK_THROWS_WITH(io::parse_spacing("1,-1,1"), Catch::Contains("expected three positive numbers"));
}

TEST_CASE("orientation codes follow nibabel's aff2axcodes", "[io][geometry]") {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  CHECK(io::orientation_codes(m) == "RAS");
  m.diagonal() << -1, -1, 1, 1;
  CHECK(io::orientation_codes(m) == "LPS");
  // Coronal slices: voxel axes (x, z, -y).
  Eigen::Matrix4d c = Eigen::Matrix4d::Identity();
  c.block<3, 3>(0, 0) << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  CHECK(io::orientation_codes(c) == "RSP");
}
