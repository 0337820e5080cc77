// Broken, truncated or unsupported volume files are refused with one clear message that names the file
// and says what was expected; nothing is read half-way.
#include <hewmesh/io/nifti_io.h>
#include <hewmesh/io/volume_io.h>

#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include "test_support.h"
#include "volume_io_fixtures.h"

using namespace hewmesh;
using namespace hewmesh::test;
namespace fs = std::filesystem;

namespace {

// Reads `file` expecting Error(kind) whose message names the file and contains every phrase.
void expect_refused(const fs::path& file, ErrorKind kind, std::initializer_list<const char*> phrases,
                    const io::ReadOptions& opts = {}) {
  try {
    io::read_volume(file, opts);
    FAIL("accepted " << file);
  } catch (const Error& e) {
    INFO(e.what());
    CHECK(e.kind() == kind);
    CHECK_THAT(e.what(), Catch::Contains(file.filename().string()));
    for (const char* p : phrases) CHECK_THAT(e.what(), Catch::Contains(p));
  }
}

fs::path small_nifti(const fs::path& dir, const char* name, DataType t = DataType::Int16) {
  auto f = dir / name;
  io::write_nifti(random_volume_of(t, {8, 6, 5}), f);
  return f;
}

}  // namespace

TEST_CASE("missing files, folders, empty files and unreadable files are refused by name", "[io][errors]") {
  auto dir = scratch_dir("bad_files");
  expect_refused(dir / "nothing.nii.gz", ErrorKind::Io, {"no such file"});
  fs::create_directories(dir / "folder.nii");
  expect_refused(dir / "folder.nii", ErrorKind::Io, {"is a directory"});
  spit(dir / "empty.nrrd", "");
  expect_refused(dir / "empty.nrrd", ErrorKind::InvalidInput, {"empty file"});
  auto locked = small_nifti(dir, "locked.nii");
  ::chmod(locked.c_str(), 0);
  if (::geteuid() != 0) {
    expect_refused(locked, ErrorKind::Io, {"cannot read", "Permission denied"});
  } else {
    WARN("running as root: permission bits do not stop reads, unreadable-file case not checked");
  }
  ::chmod(locked.c_str(), 0644);
  spit(dir / "notes.txt", "hello\n");
  expect_refused(dir / "notes.txt", ErrorKind::Unsupported, {"unknown volume format", "expected .nii"});
}

TEST_CASE("truncated voxel data is refused with the size the header needs", "[io][errors]") {
  auto dir = scratch_dir("bad_truncated");
  auto nii = small_nifti(dir, "cut.nii");
  std::string b = slurp(nii);
  b.resize(b.size() - 10);
  spit(nii, b);
  expect_refused(nii, ErrorKind::InvalidInput, {"truncated", "need 480 bytes"});
  spit(dir / "short.nii", b.substr(0, 200));
  expect_refused(dir / "short.nii", ErrorKind::InvalidInput, {"truncated", "NIfTI-1 header (348 bytes)"});

  io::write_volume(random_volume_of(DataType::UInt8, {8, 6, 5}), dir / "cut.mha");
  std::string m = slurp(dir / "cut.mha");
  spit(dir / "cut.mha", m.substr(0, m.size() - 1));
  expect_refused(dir / "cut.mha", ErrorKind::InvalidInput, {"truncated", "needs 240 bytes"});

  io::write_volume(random_volume_of(DataType::Float32, {8, 6, 5}), dir / "cut.nhdr");
  std::string r = slurp(dir / "cut.raw.gz");
  spit(dir / "cut.raw.gz", r.substr(0, r.size() / 2));
  expect_refused(dir / "cut.nhdr", ErrorKind::InvalidInput, {"cut.raw.gz (data file of cut.nhdr)", "corrupt gzip stream"});
}

TEST_CASE("header dims that do not match the data size are refused", "[io][errors]") {
  auto dir = scratch_dir("bad_dims_mismatch");
  // MetaImage claiming fewer voxels than the file holds.
  io::write_volume(random_volume_of(DataType::UInt8, {8, 6, 5}), dir / "big.mha");
  std::string m = slurp(dir / "big.mha");
  m.replace(m.find("DimSize = 8 6 5"), 15, "DimSize = 8 6 4");
  spit(dir / "big.mha", m);
  expect_refused(dir / "big.mha", ErrorKind::InvalidInput, {"data size does not match", "needs 192 bytes"});
  // NRRD claiming more.
  io::write_volume(random_volume_of(DataType::UInt8, {8, 6, 5}), dir / "small.nrrd");
  std::string n = slurp(dir / "small.nrrd");
  n.replace(n.find("sizes: 8 6 5"), 12, "sizes: 8 6 9");
  spit(dir / "small.nrrd", n);
  expect_refused(dir / "small.nrrd", ErrorKind::InvalidInput, {"truncated", "needs 432 bytes"});
}

TEST_CASE("dims of zero, negative dims and 64-bit overflowing sizes are refused before allocating", "[io][errors]") {
  auto dir = scratch_dir("bad_dims");
  auto nii = small_nifti(dir, "zero.nii");
  std::string b = slurp(nii);
  poke<int16_t>(b, 44, 0);  // dim[2]
  spit(nii, b);
  expect_refused(nii, ErrorKind::InvalidInput, {"invalid dims 8x0x5", "expected every dimension >= 1"});
  poke<int16_t>(b, 44, -6);
  spit(nii, b);
  expect_refused(nii, ErrorKind::InvalidInput, {"invalid dims 8x-6x5"});

  io::NiftiWriteOptions two{2, std::nullopt};
  io::write_nifti(random_volume_of(DataType::Float64, {4, 4, 4}), dir / "huge.nii", two);
  std::string h = slurp(dir / "huge.nii");
  for (int i = 1; i <= 3; ++i) poke<int64_t>(h, 16 + 8 * static_cast<std::size_t>(i), int64_t{1} << 40);
  spit(dir / "huge.nii", h);
  expect_refused(dir / "huge.nii", ErrorKind::InvalidInput, {"overflow a 64-bit byte count"});

  spit(dir / "huge.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 100000 100000 100000\nencoding: raw\n\nxyz");
  expect_refused(dir / "huge.nrrd", ErrorKind::InvalidInput, {"truncated", "need 1000000000000000 bytes"});
  spit(dir / "zero.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 1 0 1\nencoding: raw\n\nx");
  expect_refused(dir / "zero.nrrd", ErrorKind::InvalidInput, {"invalid NRRD sizes", "expected every size >= 1"});
  spit(dir / "zero.mha", "NDims = 3\nDimSize = 4 -1 2\nElementType = MET_UCHAR\nElementDataFile = LOCAL\nxxxxxxxx");
  expect_refused(dir / "zero.mha", ErrorKind::InvalidInput, {"invalid MetaImage DimSize", "expected integers >= 1"});
  // Found by fuzz_metaimage: ElementDataFile without NDims.
  spit(dir / "nondims.mha", "DimSize = 1 1 1\nElementDataFile = LOCAL\nx");
  expect_refused(dir / "nondims.mha", ErrorKind::InvalidInput, {"MetaImage header lacks NDims"});
}

TEST_CASE("unsupported voxel types and encodings are named in the refusal", "[io][errors]") {
  auto dir = scratch_dir("bad_types");
  auto nii = small_nifti(dir, "rgb.nii");
  std::string b = slurp(nii);
  poke<int16_t>(b, 70, 128);  // DT_RGB24
  spit(nii, b);
  expect_refused(nii, ErrorKind::Unsupported, {"NIfTI datatype RGB24 (128) is not supported", "expected uint8"});
  spit(dir / "i64.nrrd", "NRRD0004\ntype: int64\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n\n12345678");
  expect_refused(dir / "i64.nrrd", ErrorKind::Unsupported, {"NRRD type 'int64' is not supported"});
  spit(dir / "bz.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 1 1 1\nencoding: bzip2\n\nx");
  expect_refused(dir / "bz.nrrd", ErrorKind::Unsupported, {"NRRD encoding 'bzip2' is not supported"});
  spit(dir / "l.mha", "NDims = 3\nDimSize = 1 1 1\nElementType = MET_LONG_LONG\nElementDataFile = LOCAL\n12345678");
  expect_refused(dir / "l.mha", ErrorKind::Unsupported, {"MetaImage ElementType MET_LONG_LONG is not supported"});
  spit(dir / "bad.nii", std::string(400, 'x'));
  expect_refused(dir / "bad.nii", ErrorKind::InvalidInput, {"not a NIfTI file", "expected 348 (NIfTI-1) or 540"});
}

TEST_CASE("a corrupt gzip stream is refused as corrupt, not read as data", "[io][errors]") {
  auto dir = scratch_dir("bad_gzip");
  io::write_volume(random_volume_of(DataType::Float32, {16, 16, 16}), dir / "c.nii.gz");
  std::string b = slurp(dir / "c.nii.gz");
  for (std::size_t i = b.size() / 3; i < b.size() / 3 + 64; ++i) b[i] = static_cast<char>(b[i] ^ 0x5a);
  spit(dir / "c.nii.gz", b);
  expect_refused(dir / "c.nii.gz", ErrorKind::InvalidInput, {"corrupt gzip stream"});
  spit(dir / "t.nii.gz", slurp(dir / "c.nii.gz").substr(0, 30));
  expect_refused(dir / "t.nii.gz", ErrorKind::InvalidInput, {"corrupt gzip stream"});
}

TEST_CASE("NaN and Inf voxels are refused for segmentation input with their count", "[io][errors]") {
  auto dir = scratch_dir("bad_nonfinite");
  Volume v = random_volume_of(DataType::Float32, {6, 5, 4});
  v.data[1] = v.data[7] = v.data[9] = std::numeric_limits<float>::quiet_NaN();
  v.data[2] = std::numeric_limits<float>::infinity();
  v.data[3] = -std::numeric_limits<float>::infinity();
  io::write_volume(v, dir / "nan.nrrd");
  expect_refused(dir / "nan.nrrd", ErrorKind::InvalidInput, {"5 voxels are not finite (3 NaN, 2 Inf)", "expected finite"});
  io::ReadOptions o;
  o.allow_nonfinite = true;
  io::VolumeFileInfo info;
  Volume r = io::read_volume(dir / "nan.nrrd", o, &info);
  CHECK(info.nonfinite == 5);
  CHECK(io::count_nonfinite(r) == 5);
  CHECK_THROWS_WITH(io::read_labels(dir / "nan.nrrd"), Catch::Contains("not a label image"));
}

TEST_CASE("raw input with wrong --dims or without --dims is refused with both sizes", "[io][errors]") {
  auto dir = scratch_dir("bad_raw");
  spit(dir / "p.rawb", std::string(60, '\1'));
  expect_refused(dir / "p.rawb", ErrorKind::InvalidInput, {"needs --dims NX,NY,NZ and --type"});
  io::ReadOptions o;
  o.raw.dims = std::array<int64_t, 3>{5, 4, 4};
  expect_refused(dir / "p.rawb", ErrorKind::InvalidInput, {"raw data has 60 bytes but --dims 5x4x4 of uint8 needs 80"}, o);
  o.raw.dims = std::array<int64_t, 3>{5, 4, 3};
  CHECK(io::read_volume(dir / "p.rawb", o).data.size() == 60);
  io::parse_raw_type("int16le", o.raw);
  expect_refused(dir / "p.rawb", ErrorKind::InvalidInput, {"needs 120; check --dims and --type"}, o);
}

TEST_CASE("label input must be integers between 0 and 65535", "[io][errors][labels]") {
  auto dir = scratch_dir("bad_labels");
  Volume v(Grid::axis_aligned({4, 4, 4}, {1, 1, 1}));
  v.source_type = DataType::Float32;
  v.data[5] = 2.5f;
  io::write_volume(v, dir / "frac.nii");
  CHECK_THROWS_WITH(io::read_labels(dir / "frac.nii"),
                    Catch::Contains("frac.nii: not a label image: 1 non-integer") && Catch::Contains("voxel 1,1,0: 2.5"));
  v.data[5] = -1;
  v.source_type = DataType::Int16;
  io::write_volume(v, dir / "neg.nii");
  CHECK_THROWS_WITH(io::read_labels(dir / "neg.nii"), Catch::Contains("1 negative"));
  v.data[5] = 70000;
  v.source_type = DataType::Int32;
  io::write_volume(v, dir / "big.nii");
  CHECK_THROWS_WITH(io::read_labels(dir / "big.nii"), Catch::Contains("1 above 65535") && Catch::Contains("expected integers 0..65535"));
}

TEST_CASE("a failed write leaves no partial file and keeps the existing target", "[io][errors]") {
  auto dir = scratch_dir("bad_write");
  Volume v = random_volume_of(DataType::UInt8, {4, 4, 4});
  io::write_volume(v, dir / "keep.nii");
  std::string before = slurp(dir / "keep.nii");
  Volume broken = v;
  broken.grid.voxel_to_world.block<3, 1>(0, 1).setZero();  // degenerate: refused before writing
  CHECK_THROWS_WITH(io::write_volume(broken, dir / "keep.nii"), Catch::Contains("degenerate voxel-to-world"));
  CHECK(slurp(dir / "keep.nii") == before);
  CHECK_THROWS_WITH(io::write_volume(v, dir / "no_such_folder" / "x.nii"), Catch::Contains("does not exist"));
  CHECK_THROWS_WITH(io::write_volume(v, dir / "x.vtk"), Catch::Contains("unknown output format"));
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  CHECK(files == 1);
}

TEST_CASE("a volume that needs more memory than the limit is refused before allocating, naming both sizes",
          "[io][errors][memory]") {
  const auto dir = scratch_dir("volume_memory_limit");
  for (const char* name : {"m.nii", "m.nii.gz", "m.nrrd", "m.mha"}) {
    INFO(name);
    const fs::path f = dir / name;
    const Volume v = random_volume_of(DataType::UInt8, {10, 10, 10});
    name[2] == 'n' && name[3] == 'i' ? io::write_nifti(v, f) : io::write_volume(v, f);
    io::ReadOptions o;
    o.max_bytes = 3999;  // 1000 floats need 4000 bytes
    expect_refused(f, ErrorKind::InvalidInput, {"needs 3.9 KiB", "10x10x10 float32 voxels", "the memory limit is"}, o);
    o.max_bytes = 4000;
    CHECK(io::read_volume(f, o).data.size() == 1000);
    o.max_bytes = 5999;  // labels need 2 bytes a voxel more
    CHECK_THROWS_WITH(io::read_labels(f, o), Catch::Contains("uint16 labels"));
    o.max_bytes = 1000;  // the stored uint8 values fit where floats do not
    CHECK(io::read_volume_typed(f, o).bytes.size() == 1000);
  }
  CHECK(io::available_memory() > (uint64_t{1} << 20));
}

TEST_CASE("read_volume_typed keeps every stored type and value, which write_volume stores again exactly",
          "[io][typed]") {
  const auto dir = scratch_dir("volume_typed");
  io::TypedVolume v;
  v.grid = Grid::axis_aligned({3, 1, 1}, {0.5, 1, 2});
  auto put = [&](DataType t, auto... x) {
    v.type = t;
    v.bytes.clear();
    for (auto y : {x...}) {
      const auto* p = reinterpret_cast<const unsigned char*>(&y);
      v.bytes.insert(v.bytes.end(), p, p + sizeof y);
    }
  };
  for (int k = 0; k < 3; ++k) {
    if (k == 0) put(DataType::UInt32, uint32_t{16777217}, uint32_t{4294967295u}, uint32_t{0});
    if (k == 1) put(DataType::Int32, int32_t{-2147483647 - 1}, int32_t{16777217}, int32_t{-1});
    if (k == 2) put(DataType::Float64, 0.1 + 0.2, 1e-300, -1.0 / 3);
    for (const char* name : {"t.nii", "t.nii.gz", "t.nrrd", "t.nhdr", "t.mha", "t.mhd"}) {
      INFO(to_string(v.type) << " " << name);
      io::write_volume(v, dir / name);
      const io::TypedVolume r = io::read_volume_typed(dir / name);
      CHECK(r.type == v.type);
      CHECK(r.bytes == v.bytes);
    }
  }
  put(DataType::UInt16, uint16_t{65535}, uint16_t{0}, uint16_t{1});
  CHECK_THROWS_WITH(io::write_volume(v, dir / "u8.nii", DataType::UInt8), Catch::Contains("do not fit the requested type uint8"));
  CHECK_FALSE(fs::exists(dir / "u8.nii"));
  io::write_volume(v, dir / "i32.nrrd", DataType::Int32);
  const io::TypedVolume r = io::read_volume_typed(dir / "i32.nrrd");
  CHECK(r.type == DataType::Int32);
  CHECK(r.value(0) == 65535);
}
