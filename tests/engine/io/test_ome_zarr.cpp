// OME-Zarr images and labels: volumes and labels round-trip through a .zarr store with their voxels,
// stored type and full voxel-to-world transform; the pyramid levels are the 2×2×2 mean (images) and mode
// (labels) with NGFF scales and translations that place each level on the same world grid; foreign NGFF
// metadata (micrometer units, channel axes) maps to millimetre grids; label images join an existing image;
// and malformed stores are one clear error naming the store and the key.
#include <hewmesh/error.h>
#include <hewmesh/io/ome_zarr.h>
#include <hewmesh/io/volume_io.h>

#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>

#include "test_support.h"
#include "volume_io_fixtures.h"

using namespace hewmesh;
using namespace hewmesh::io;
using namespace hewmesh::test;
namespace fs = std::filesystem;

namespace {

void write_text(const fs::path& p, const std::string& s) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << s;
}

LabelVolume blob_labels(const Grid& g) {
  LabelVolume l(g);
  for (int64_t z = 0; z < g.dims[2]; ++z)
    for (int64_t y = 0; y < g.dims[1]; ++y)
      for (int64_t x = 0; x < g.dims[0]; ++x)
        l.at(x, y, z) = static_cast<uint16_t>(((x / 3) + 2 * (y / 4) + 3 * (z / 2)) % 5);
  return l;
}

std::string error_of(const std::function<void()>& f, ErrorKind* kind = nullptr) {
  try {
    f();
  } catch (const Error& e) {
    if (kind) *kind = e.kind();
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("a volume round-trips through .zarr with its voxels, type and voxel-to-world transform", "[io][ome-zarr]") {
  auto dir = scratch_dir("ome_zarr_volume");
  for (DataType t : {DataType::UInt8, DataType::UInt16, DataType::Int16, DataType::Float32}) {
    DYNAMIC_SECTION(to_string(t)) {
      Volume v = random_volume_of(t, {21, 14, 9}, 3);
      WriteOptions o;
      o.zarr.chunks = {8, 5, 4};
      io::write_volume(v, dir / "v.zarr", o);
      VolumeFileInfo info;
      Volume back = io::read_volume(dir / "v.zarr", {}, &info);
      CHECK(info.format == "ome-zarr 0.4");
      CHECK(info.type == t);
      CHECK(info.chunks == std::array<int64_t, 3>{8, 5, 4});
      CHECK(info.compressor == "blosc lz4 clevel 5 shuffle byte");
      CHECK(back.grid.same_geometry(v.grid));
      CHECK(back.data == v.data);
    }
  }
}

TEST_CASE("labels written to .zarr read back from the store, its labels group and the root image", "[io][ome-zarr][labels]") {
  auto dir = scratch_dir("ome_zarr_labels");
  Grid g = oblique_grid({19, 23, 11});
  g.sform_code = 4;
  const LabelVolume l = blob_labels(g);
  WriteOptions o;
  o.zarr.chunks = {16, 16, 16};
  o.zarr.compressor = ZarrCodec::Zstd;
  io::write_labels(l, dir / "seg.zarr", o);
  const LabelVolume back = io::read_labels(dir / "seg.zarr");
  CHECK(back.data == l.data);
  CHECK(back.grid.same_geometry(l.grid));
  CHECK(back.grid.sform_code == 4);
  CHECK(io::read_labels(dir / "seg.zarr/labels/segmentation").data == l.data);
  CHECK(io::read_volume(dir / "seg.zarr").data.size() == l.data.size());
  const OmeImage img = open_ome_zarr(dir / "seg.zarr", "labels/segmentation");
  CHECK(img.image_label);
  CHECK(img.arrays[0].meta().type == DataType::UInt8);
  CHECK(open_ome_zarr(dir / "seg.zarr").labels == std::vector<std::string>{"segmentation"});
}

TEST_CASE("pyramid levels are the 2x2x2 mean or mode, placed on the same world grid", "[io][ome-zarr][pyramid]") {
  auto dir = scratch_dir("ome_zarr_pyramid");
  Volume v = random_volume_of(DataType::UInt8, {13, 10, 7}, 9);
  WriteOptions o;
  o.zarr.pyramid_levels = 3;
  io::write_volume(v, dir / "v.zarr", o);
  const OmeImage img = open_ome_zarr(dir / "v.zarr");
  REQUIRE(img.levels.size() == 3);
  const Grid g1 = img.grid(1);
  CHECK(g1.dims == std::array<int64_t, 3>{7, 5, 4});
  // Coarse voxel (i,j,k) sits at the centre of fine voxels 2i..2i+1: world of fine index 2i + 0.5.
  const Eigen::Vector3d w1 = g1.to_world(2, 1, 3), w0 = v.grid.to_world(4.5, 2.5, 6.5);
  CHECK((w1 - w0).norm() < 1e-9);
  const Volume l1 = read_ome_zarr_region(img, 1, 0, {0, 0, 0}, g1.dims);
  int64_t wrong = 0;
  for (int64_t z = 0; z < 4; ++z)
    for (int64_t y = 0; y < 5; ++y)
      for (int64_t x = 0; x < 7; ++x) {
        double sum = 0;
        int n = 0;
        for (int64_t dz = 0; dz < 2; ++dz)
          for (int64_t dy = 0; dy < 2; ++dy)
            for (int64_t dx = 0; dx < 2; ++dx)
              if (v.grid.contains(2 * x + dx, 2 * y + dy, 2 * z + dz)) sum += v.at(2 * x + dx, 2 * y + dy, 2 * z + dz), ++n;
        wrong += l1.at(x, y, z) != static_cast<float>(std::nearbyint(sum / n));
      }
  CHECK(wrong == 0);

  LabelVolume l(Grid::axis_aligned({4, 2, 2}, {1, 1, 1}));
  l.data = {1, 1, 2, 2, 3, 1, 2, 5, 1, 4, 2, 5, 3, 3, 5, 5};  // blocks: x 0..1 -> 1 wins (3 of 8); x 2..3 -> 2 and 5 tie: 2
  WriteOptions lo;
  lo.zarr.pyramid_levels = 2;
  io::write_labels(l, dir / "l.zarr", lo);
  const OmeImage li = open_ome_zarr(dir / "l.zarr", "labels/segmentation");
  const Volume m = read_ome_zarr_region(li, 1, 0, {0, 0, 0}, {2, 1, 1});
  CHECK(m.data == std::vector<float>{1, 2});
}

TEST_CASE("the default pyramid halves until every side is below 64 voxels", "[io][ome-zarr][pyramid]") {
  CHECK(pyramid_level_count({181, 217, 181}, 0) == 3);
  CHECK(pyramid_level_count({63, 10, 10}, 0) == 1);
  CHECK(pyramid_level_count({2048, 2048, 2048}, 0) == 7);
  CHECK(pyramid_level_count({5, 5, 5}, 9) == 4);  // 5, 3, 2, 1: no level past one voxel
}

TEST_CASE("labels written to an existing image store join it under labels/", "[io][ome-zarr][labels]") {
  auto dir = scratch_dir("ome_zarr_join");
  Volume v = random_volume_of(DataType::UInt16, {12, 9, 8}, 4);
  io::write_volume(v, dir / "img.zarr");
  const LabelVolume l = blob_labels(v.grid);
  io::write_labels(l, dir / "img.zarr");
  WriteOptions o;
  o.zarr.label_name = "second";
  io::write_labels(l, dir / "img.zarr", o);
  CHECK(io::read_volume(dir / "img.zarr").data == v.data);
  CHECK(open_ome_zarr(dir / "img.zarr").labels == std::vector<std::string>{"segmentation", "second"});
  CHECK(io::read_labels(dir / "img.zarr").data == l.data);
  CHECK(io::read_labels(dir / "img.zarr/labels/second").data == l.data);
}

TEST_CASE("NGFF axes, units and transforms map to a millimetre grid and time and channel axes are volumes", "[io][ome-zarr]") {
  auto dir = scratch_dir("ome_zarr_foreign");
  const fs::path store = dir / "f.zarr";
  write_text(store / ".zgroup", R"({"zarr_format":2})");
  write_text(store / ".zattrs", R"({"multiscales":[{"version":"0.4","axes":[
      {"name":"c","type":"channel"},{"name":"z","type":"space","unit":"micrometer"},
      {"name":"y","type":"space","unit":"micrometer"},{"name":"x","type":"space","unit":"micrometer"}],
    "datasets":[{"path":"s0","coordinateTransformations":[{"type":"scale","scale":[1,20,10,5]},
                                                         {"type":"translation","translation":[0,100,200,300]}]}]}]})");
  write_text(store / "s0/.zarray", R"({"zarr_format":2,"shape":[2,3,4,5],"chunks":[1,2,2,2],"dtype":"|u1","fill_value":9,
      "order":"C","compressor":null,"filters":null,"dimension_separator":"/"})");
  ReadOptions ro;
  ro.volume_index = 1;
  VolumeFileInfo info;
  const Volume v = io::read_volume(store, ro, &info);
  CHECK(info.volumes == 2);
  CHECK(v.grid.dims == std::array<int64_t, 3>{5, 4, 3});
  CHECK(v.grid.spacing[0] == Approx(0.005));
  CHECK(v.grid.spacing[2] == Approx(0.020));
  CHECK(v.grid.to_world(0, 0, 0).isApprox(Eigen::Vector3d(0.3, 0.2, 0.1)));
  CHECK(v.data[0] == 9);  // no chunk written: fill_value
  CHECK_THAT(error_of([&] { io::read_volume(store); }), Catch::Contains("--volume"));
}

TEST_CASE("malformed OME-Zarr stores are one clear error naming the store and the key", "[io][ome-zarr][errors]") {
  auto dir = scratch_dir("ome_zarr_bad");
  const std::string arr = R"({"zarr_format":2,"shape":[2,2,2],"chunks":[2,2,2],"dtype":"|u1","fill_value":0,"order":"C","compressor":null,"filters":null})";
  auto make = [&](const std::string& name, const std::string& attrs) {
    const fs::path s = dir / (name + ".zarr");
    write_text(s / ".zgroup", R"({"zarr_format":2})");
    if (!attrs.empty()) write_text(s / ".zattrs", attrs);
    write_text(s / "0/.zarray", arr);
    return s;
  };
  const std::string axes = R"("axes":[{"name":"z","type":"space"},{"name":"y","type":"space"},{"name":"x","type":"space"}])";
  struct Case {
    std::string name, attrs, key, phrase;
  };
  const Case cases[] = {
      {"noattrs", "", ".zattrs", "missing"},
      {"badjson", "{", ".zattrs", "not valid JSON"},
      {"nomulti", "{}", ".zattrs", "no \"multiscales\""},
      {"nodatasets", R"({"multiscales":[{"version":"0.4",)" + axes + "}]}", ".zattrs", "no \"datasets\""},
      {"axes", R"({"multiscales":[{"version":"0.4","axes":[{"name":"x"},{"name":"y"},{"name":"z"}],"datasets":[{"path":"0"}]}]})",
       ".zattrs", "z, y, x last"},
      {"unit", R"({"multiscales":[{"version":"0.4","axes":[{"name":"z","unit":"parsec"},{"name":"y"},{"name":"x"}],"datasets":[{"path":"0"}]}]})",
       ".zattrs", "unit 'parsec'"},
      {"missingarray", R"({"multiscales":[{"version":"0.4",)" + axes + R"(,"datasets":[{"path":"1"}]}]})", "1/.zarray", "missing"},
      {"scale", R"({"multiscales":[{"version":"0.4",)" + axes +
                    R"(,"datasets":[{"path":"0","coordinateTransformations":[{"type":"scale","scale":[1,0,1]}]}]}]})",
       ".zattrs", "positive"},
  };
  for (const auto& c : cases) {
    DYNAMIC_SECTION(c.name) {
      const fs::path s = make(c.name, c.attrs);
      ErrorKind kind = ErrorKind::Internal;
      const std::string msg = error_of([&] { io::read_volume(s); }, &kind);
      INFO(msg);
      CHECK(kind != ErrorKind::Internal);
      CHECK(msg.find(s.string() + ": " + c.key + ": ") == 0);
      CHECK(msg.find(c.phrase) != std::string::npos);
    }
  }
  SECTION("writing over a folder that is not a Zarr store is refused") {
    fs::create_directories(dir / "plain.zarr");
    write_text(dir / "plain.zarr" / "keep.txt", "mine");
    Volume v(Grid::axis_aligned({2, 2, 2}, {1, 1, 1}));
    CHECK_THAT(error_of([&] { io::write_volume(v, dir / "plain.zarr"); }), Catch::Contains("not a Zarr store"));
    CHECK(fs::exists(dir / "plain.zarr" / "keep.txt"));
  }
}

TEST_CASE("a path names a store and a group at its first component ending in .zarr", "[io][ome-zarr]") {
  fs::path store;
  std::string group;
  CHECK(split_zarr_path("/a/b.zarr/labels/seg", store, group));
  CHECK(store == "/a/b.zarr");
  CHECK(group == "labels/seg");
  CHECK(split_zarr_path("x.zarr/", store, group));
  CHECK(group.empty());
  CHECK_FALSE(split_zarr_path("/a/b.nii.gz", store, group));
}
