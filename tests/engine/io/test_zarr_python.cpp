// Cross-check with python3-zarr (Debian python3-zarr and python3-numcodecs; skipped when absent): python
// reads every voxel, chunk shape, compressor, separator, dtype, pyramid level and the labels metadata of
// the stores we write, and we read every voxel of the stores python writes (every dtype, compressor,
// blosc inner codec and shuffle, both separators, C and F order, ragged edge chunks, missing chunks).
#include <hewmesh/io/ome_zarr.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/io/zarr_store.h>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "test_support.h"
#include "volume_io_fixtures.h"

using namespace hewmesh;
using namespace hewmesh::io;
using namespace hewmesh::test;
namespace fs = std::filesystem;

namespace {

std::string python() {
  const char* p = std::getenv("HEWMESH_PYTHON");
  return p && *p ? p : HEWMESH_TEST_PYTHON;
}

bool have_zarr() { return std::system((python() + " -c 'import zarr, numcodecs' > /dev/null 2>&1").c_str()) == 0; }

fs::path script(const char* name) { return fs::path(HEWMESH_SOURCE_DIR) / "tests/engine/io/zarr_python" / name; }

int run_python(const fs::path& py, const fs::path& arg, const fs::path& log) {
  const std::string cmd = python() + " " + py.string() + " " + arg.string() + " > " + log.string() + " 2>&1";
  return std::system(cmd.c_str());
}

template <class T>
std::vector<T> read_raw(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
  std::vector<T> out(bytes.size() / sizeof(T));
  std::memcpy(out.data(), bytes.data(), out.size() * sizeof(T));
  return out;
}

fs::path store_name(int n) {
  std::string s = "s";
  s += std::to_string(n);
  return s + ".zarr";
}

bool same(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

nlohmann::json compressor_json(const ZarrCompressor& c) {
  if (c.id.empty()) return nullptr;
  if (c.id == "blosc")
    return {{"id", "blosc"}, {"cname", c.cname}, {"clevel", c.level}, {"shuffle", c.shuffle}, {"blocksize", c.blocksize}};
  return {{"id", c.id}, {"level", c.level}};
}

nlohmann::json entry(const char* kind, const fs::path& store, const Grid& g, DataType t, const ZarrWriteOptions& o, int levels) {
  const Eigen::Vector3d origin = g.voxel_to_world.block<3, 1>(0, 3);
  return {{"kind", kind},
          {"store", store.string()},
          {"expect", store.string() + ".expect"},
          {"dims", g.dims},
          {"spacing", g.spacing},
          {"origin", {origin[0], origin[1], origin[2]}},
          {"dtype", zarr_dtype(t)},
          {"chunks", o.chunks},
          {"compressor", compressor_json(zarr_compressor(o.compressor, o.level))},
          {"separator", std::string(1, o.dimension_separator)},
          {"levels", levels}};
}

}  // namespace

TEST_CASE("python3-zarr reads every voxel, chunk, codec, dtype, pyramid level and label attribute we write",
          "[io][zarr][python]") {
  if (!have_zarr()) HEWMESH_SKIP("python3 with zarr and numcodecs not available (apt install python3-zarr python3-numcodecs)");
  const fs::path dir = scratch_dir("zarr_python_reads_ours");
  const Grid g = Grid::axis_aligned({23, 17, 11}, {0.5, 0.75, 2.0}, {-10, 5, 3});
  const DataType types[] = {DataType::UInt8,  DataType::Int8,  DataType::UInt16,  DataType::Int16,
                            DataType::UInt32, DataType::Int32, DataType::Float32, DataType::Float64};
  const ZarrCodec codecs[] = {ZarrCodec::None, ZarrCodec::Zlib, ZarrCodec::Gzip, ZarrCodec::Zstd, ZarrCodec::BloscLz4, ZarrCodec::BloscZstd};
  nlohmann::json manifest = nlohmann::json::array();
  int n = 0;
  for (ZarrCodec c : codecs)
    for (char sep : {'.', '/'}) {
      ZarrWriteOptions o;
      o.chunks = {8, 5, 4};
      o.compressor = c;
      o.dimension_separator = sep;
      o.pyramid_levels = 3;
      for (DataType t : types) {
        Volume v = random_volume_of(t, g.dims, static_cast<unsigned>(++n));
        v.grid = g;
        const fs::path store = dir / store_name(n);
        write_ome_zarr_image(v, store, o);
        std::ofstream(store.string() + ".expect", std::ios::binary)
            .write(reinterpret_cast<const char*>(v.data.data()), static_cast<std::streamsize>(v.data.size() * sizeof(float)));
        manifest.push_back(entry("image", store, g, t, o, 3));
      }
      LabelVolume l(g);
      for (std::size_t i = 0; i < l.data.size(); ++i) l.data[i] = static_cast<uint16_t>((i / 7 + i / 131) % (sep == '/' ? 6 : 300));
      const fs::path store = dir / store_name(++n);
      write_ome_zarr_labels(l, store, o);
      std::ofstream(store.string() + ".expect", std::ios::binary)
          .write(reinterpret_cast<const char*>(l.data.data()), static_cast<std::streamsize>(l.data.size() * sizeof(uint16_t)));
      manifest.push_back(entry("labels", store, g, sep == '/' ? DataType::UInt8 : DataType::UInt16, o, 3));
    }
  std::ofstream(dir / "manifest.json") << manifest.dump(1);
  const int rc = run_python(script("check_hewmesh_stores.py"), dir / "manifest.json", dir / "python.log");
  INFO(slurp(dir / "python.log"));
  CHECK(rc == 0);
}

TEST_CASE("we read every voxel of what python3-zarr writes: dtypes, codecs, separators, orders, missing chunks, NGFF",
          "[io][zarr][python]") {
  if (!have_zarr()) HEWMESH_SKIP("python3 with zarr and numcodecs not available (apt install python3-zarr python3-numcodecs)");
  const fs::path dir = scratch_dir("zarr_we_read_python");
  const int rc = run_python(script("write_python_stores.py"), dir, dir / "python.log");
  INFO(slurp(dir / "python.log"));
  REQUIRE(rc == 0);
  const auto manifest = nlohmann::json::parse(slurp(dir / "manifest.json"));
  REQUIRE(manifest.size() > 100);
  for (const auto& e : manifest) {
    const fs::path store = e["store"].get<std::string>();
    INFO(store.string() << " " << e.dump());
    const ZarrArray a = ZarrArray::open(store);
    const std::vector<double> expect = read_raw<double>(e["expect"].get<std::string>());
    ZarrBox all{{0, 0, 0}, a.meta().shape};
    std::vector<double> got(static_cast<std::size_t>(all.elements()));
    a.read_region(all, DataType::Float64, got.data());
    REQUIRE(got.size() == expect.size());
    int64_t wrong = 0;
    for (std::size_t i = 0; i < got.size(); ++i) wrong += !same(got[i], expect[i]);
    CHECK(wrong == 0);
    // The same store through read_volume (a bare array: 1 mm, identity) and one region across chunks.
    ReadOptions ro;
    ro.allow_nonfinite = true;
    const Volume v = io::read_volume(store, ro);
    CHECK(v.grid.dims == std::array<int64_t, 3>{17, 13, 11});
    wrong = 0;
    for (std::size_t i = 0; i < got.size(); ++i) wrong += !same(v.data[i], static_cast<float>(expect[i]));
    CHECK(wrong == 0);
    const OmeImage img = open_ome_zarr(store);
    const Volume r = read_ome_zarr_region(img, 0, 0, {3, 2, 1}, {16, 9, 10});
    wrong = 0;
    for (int64_t z = 1; z < 10; ++z)
      for (int64_t y = 2; y < 9; ++y)
        for (int64_t x = 3; x < 16; ++x)
          wrong += !same(r.at(x - 3, y - 2, z - 1), static_cast<float>(expect[static_cast<std::size_t>((z * 13 + y) * 17 + x)]));
    CHECK(wrong == 0);
  }
  SECTION("an NGFF image with a channel axis, micrometre units, two levels and a label image") {
    const fs::path img = dir / "image.zarr";
    ReadOptions ro;
    ro.volume_index = 1;
    VolumeFileInfo info;
    const Volume v = io::read_volume(img, ro, &info);
    CHECK(info.format == "ome-zarr 0.4");
    CHECK(info.volumes == 2);
    CHECK(info.levels.size() == 2);
    CHECK(info.label_images == std::vector<std::string>{"cells"});
    CHECK(v.grid.dims == std::array<int64_t, 3>{11, 10, 9});
    CHECK(v.grid.spacing[0] == Approx(0.00025));
    CHECK(v.grid.spacing[2] == Approx(0.002));
    CHECK(v.grid.to_world(0, 0, 0).isApprox(Eigen::Vector3d(0.030, 0.020, 0.010)));
    const auto expect = read_raw<double>(img.string() + ".expect1");
    CHECK(std::vector<float>(expect.begin(), expect.end()) == v.data);
    const OmeImage o = open_ome_zarr(img);
    const Volume l1 = read_ome_zarr_region(o, 1, 1, {0, 0, 0}, o.grid(1).dims);
    const auto level1 = read_raw<double>(img.string() + ".level1");
    CHECK(std::vector<float>(level1.begin(), level1.end()) == l1.data);
    CHECK(o.grid(1).spacing[0] == Approx(0.0005));
    const LabelVolume labels = io::read_labels(img);
    const auto lab = read_raw<double>(img.string() + ".labels");
    CHECK(std::vector<uint16_t>(lab.begin(), lab.end()) == labels.data);
  }
}
