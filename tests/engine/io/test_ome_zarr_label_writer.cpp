// OmeLabelWriter: a label store written a block of whole chunks at a time (out of order, rewritten, from
// several threads) and committed is the store write_ome_zarr_labels writes from the whole volume (the same
// files, .zarray and .zattrs JSON and decoded values at every level); misaligned blocks are refused; a
// writer never committed leaves nothing behind; an existing folder is refused or replaced only at commit;
// and python3-zarr reads every level (skipped when it is missing).
#include <hewmesh/error.h>
#include <hewmesh/io/ome_zarr.h>
#include <hewmesh/io/zarr_store.h>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <random>
#include <set>
#include <thread>

#include "test_support.h"
#include "volume_io_fixtures.h"

using namespace hewmesh;
using namespace hewmesh::io;
using namespace hewmesh::test;
namespace fs = std::filesystem;
using Box3 = std::array<int64_t, 3>;

namespace {

// Labels in blobs of a few voxels (so the 2×2×2 modes have ties and clear winners), values 0 .. max_label,
// with some values missing; the oblique grid with xform codes set.
LabelVolume blob_labels(const Box3& dims, uint16_t max_label, unsigned seed) {
  Grid g = oblique_grid(dims);
  g.sform_code = 2;
  g.qform_code = 1;
  LabelVolume l(g);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> value(0, max_label);
  std::vector<uint16_t> table(997);
  for (auto& t : table) t = static_cast<uint16_t>(value(rng) / 3 * 3);  // every third value only
  for (int64_t z = 0; z < dims[2]; ++z)
    for (int64_t y = 0; y < dims[1]; ++y)
      for (int64_t x = 0; x < dims[0]; ++x)
        l.at(x, y, z) = table[static_cast<std::size_t>((x / 3 + 7 * (y / 2) + 31 * (z / 3) + (x * y * z) % 5) % 997)];
  return l;
}

// The voxels [b, e) of l, x fastest.
std::vector<uint16_t> crop(const LabelVolume& l, const Box3& b, const Box3& e) {
  std::vector<uint16_t> out;
  for (int64_t z = b[2]; z < e[2]; ++z)
    for (int64_t y = b[1]; y < e[1]; ++y)
      for (int64_t x = b[0]; x < e[0]; ++x) out.push_back(l.at(x, y, z));
  return out;
}

// The blocks of `block` voxels (multiples of the chunks) covering dims, clipped at dims, shuffled.
std::vector<std::pair<Box3, Box3>> blocks_of(const Box3& dims, const Box3& block, unsigned seed) {
  std::vector<std::pair<Box3, Box3>> out;
  for (int64_t z = 0; z < dims[2]; z += block[2])
    for (int64_t y = 0; y < dims[1]; y += block[1])
      for (int64_t x = 0; x < dims[0]; x += block[0])
        out.push_back({{x, y, z}, {std::min(dims[0], x + block[0]), std::min(dims[1], y + block[1]), std::min(dims[2], z + block[2])}});
  std::shuffle(out.begin(), out.end(), std::mt19937(seed));
  return out;
}

void write_blocks(OmeLabelWriter& w, const LabelVolume& l, const Box3& block, unsigned seed) {
  for (const auto& [b, e] : blocks_of(l.grid.dims, block, seed)) w.write_region(b, e, crop(l, b, e));
}

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

// Every file and folder under `root`, relative; `meta_only` keeps the .zgroup, .zattrs and .zarray files.
std::set<std::string> tree(const fs::path& root, bool meta_only) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    const std::string name = e.path().filename().string();
    if (meta_only && name != ".zgroup" && name != ".zattrs" && name != ".zarray") continue;
    out.insert(fs::relative(e.path(), root).string());
  }
  return out;
}

std::vector<uint16_t> all_values(const ZarrArray& a) {
  const auto& s = a.meta().shape;
  std::vector<uint16_t> out(static_cast<std::size_t>(s[0] * s[1] * s[2]));
  a.read_region(ZarrBox{{0, 0, 0}, s}, DataType::UInt16, out.data());
  return out;
}

// `ours` is the store write_ome_zarr_labels wrote as `theirs`: the same files (chunks included when
// `same_chunks`), the same .zgroup, .zattrs and .zarray JSON, and the same decoded values at every level.
void check_same_store(const fs::path& ours, const fs::path& theirs, bool same_chunks = true) {
  REQUIRE(tree(ours, true) == tree(theirs, true));
  if (same_chunks) CHECK(tree(ours, false) == tree(theirs, false));
  for (const std::string& f : tree(theirs, true)) {
    INFO(f);
    CHECK(read_json(ours / f) == read_json(theirs / f));
  }
  const OmeImage a = open_ome_zarr(ours, "labels/segmentation"), b = open_ome_zarr(theirs, "labels/segmentation");
  REQUIRE(a.arrays.size() == b.arrays.size());
  for (std::size_t k = 0; k < b.arrays.size(); ++k) {
    INFO("level " << k);
    const ZarrArrayMeta &ma = a.arrays[k].meta(), &mb = b.arrays[k].meta();
    CHECK(ma.shape == mb.shape);
    CHECK(ma.chunks == mb.chunks);
    CHECK(ma.type == mb.type);
    CHECK(ma.big_endian == mb.big_endian);
    CHECK(ma.fill_value == mb.fill_value);
    CHECK(ma.fortran_order == mb.fortran_order);
    CHECK(describe(ma.compressor) == describe(mb.compressor));
    CHECK(ma.dimension_separator == mb.dimension_separator);
    CHECK(all_values(a.arrays[k]) == all_values(b.arrays[k]));
  }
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

std::string python() {
  const char* p = std::getenv("HEWMESH_PYTHON");
  return p && *p ? p : HEWMESH_TEST_PYTHON;
}

bool have_zarr() { return std::system((python() + " -c 'import zarr, numcodecs' > /dev/null 2>&1").c_str()) == 0; }

nlohmann::json compressor_json(const ZarrCompressor& c) {
  if (c.id.empty()) return nullptr;
  if (c.id == "blosc")
    return {{"id", "blosc"}, {"cname", c.cname}, {"clevel", c.level}, {"shuffle", c.shuffle}, {"blocksize", c.blocksize}};
  return {{"id", c.id}, {"level", c.level}};
}

}  // namespace

TEST_CASE("a label store written a block at a time and committed is the store written from the whole volume",
          "[io][ome-zarr][labels][label-writer]") {
  struct Shape {
    Box3 dims, chunks, block;
  };
  const Shape shapes[] = {{{70, 45, 33}, {16, 16, 8}, {32, 16, 16}},  // dims not multiples of the chunks or blocks
                          {{37, 29, 21}, {8, 8, 8}, {8, 16, 24}},
                          {{20, 13, 9}, {64, 64, 64}, {20, 13, 9}}};  // chunks clamped to dims
  const fs::path dir = scratch_dir("label_writer_same");
  int n = 0;
  for (const Shape& s : shapes)
    for (DataType t : {DataType::UInt8, DataType::UInt16})
      for (int levels : {0, 1, 4})
        for (char sep : {'.', '/'}) {
          ++n;
          DYNAMIC_SECTION(s.dims[0] << "x" << s.dims[1] << "x" << s.dims[2] << " " << to_string(t) << " levels " << levels << " sep "
                                    << sep) {
            const LabelVolume l = blob_labels(s.dims, t == DataType::UInt8 ? 200 : 1200, static_cast<unsigned>(n));
            ZarrWriteOptions o;
            o.chunks = s.chunks;
            o.pyramid_levels = levels;
            o.dimension_separator = sep;
            if (n % 3 == 0) o.compressor = ZarrCodec::Zstd;
            const fs::path theirs = dir / ("whole" + std::to_string(n) + ".zarr"), ours = dir / ("blocks" + std::to_string(n) + ".zarr");
            write_ome_zarr_labels(l, theirs, o);
            OmeLabelWriter w(l.grid, t, ours, o);
            CHECK(w.chunks() == Box3{std::min(s.chunks[0], s.dims[0]), std::min(s.chunks[1], s.dims[1]), std::min(s.chunks[2], s.dims[2])});
            CHECK(w.grid().same_geometry(l.grid));
            write_blocks(w, l, s.block, static_cast<unsigned>(n));
            CHECK_FALSE(fs::exists(ours));
            w.commit();
            check_same_store(ours, theirs);
          }
        }
}

TEST_CASE("level 0 reads back what was written, unwritten chunks as 0, and a region written again holds the new values",
          "[io][ome-zarr][labels][label-writer]") {
  const fs::path dir = scratch_dir("label_writer_rewrite");
  const Box3 dims{70, 45, 33};
  LabelVolume first = blob_labels(dims, 40, 1), second = blob_labels(dims, 40, 2);
  ZarrWriteOptions o;
  o.chunks = {16, 16, 8};
  o.pyramid_levels = 3;
  OmeLabelWriter w(first.grid, DataType::UInt8, dir / "ours.zarr", o);
  // Everything but the block [32, 64) × [16, 32) × [16, 24) once, then [16, 48) × [0, 45) × [8, 33) again.
  LabelVolume expect(first.grid);
  for (const auto& [b, e] : blocks_of(dims, {16, 16, 8}, 3)) {
    if (b == Box3{32, 16, 16} || b == Box3{48, 16, 16}) continue;
    w.write_region(b, e, crop(first, b, e));
    for (int64_t z = b[2]; z < e[2]; ++z)
      for (int64_t y = b[1]; y < e[1]; ++y)
        for (int64_t x = b[0]; x < e[0]; ++x) expect.at(x, y, z) = first.at(x, y, z);
  }
  const Box3 lo{5, 3, 2}, hi{69, 44, 31};  // any box, not on the chunk grid
  std::vector<uint16_t> back(static_cast<std::size_t>((hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2])));
  w.read_region(lo, hi, back);
  CHECK(back == crop(expect, lo, hi));
  CHECK(crop(expect, {32, 16, 16}, {64, 32, 24}) == std::vector<uint16_t>(32 * 16 * 8, 0));

  const Box3 b{16, 0, 8}, e{48, 45, 33};
  w.write_region(b, e, crop(second, b, e));
  for (int64_t z = b[2]; z < e[2]; ++z)
    for (int64_t y = b[1]; y < e[1]; ++y)
      for (int64_t x = b[0]; x < e[0]; ++x) expect.at(x, y, z) = second.at(x, y, z);
  w.read_region(lo, hi, back);
  CHECK(back == crop(expect, lo, hi));
  w.commit();
  write_ome_zarr_labels(expect, dir / "theirs.zarr", o);
  check_same_store(dir / "ours.zarr", dir / "theirs.zarr", false);  // ours lacks the chunk never written
}

TEST_CASE("label blocks written from several threads at once make the same store", "[io][ome-zarr][labels][label-writer]") {
  const fs::path dir = scratch_dir("label_writer_threads");
  const LabelVolume l = blob_labels({61, 40, 35}, 900, 4);
  ZarrWriteOptions o;
  o.chunks = {16, 8, 8};
  o.pyramid_levels = 3;
  write_ome_zarr_labels(l, dir / "theirs.zarr", o);
  OmeLabelWriter w(l.grid, DataType::UInt16, dir / "ours.zarr", o);
  const auto blocks = blocks_of(l.grid.dims, {32, 16, 8}, 5);
  std::vector<std::thread> threads;
  for (std::size_t t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (std::size_t i = t; i < blocks.size(); i += 4) w.write_region(blocks[i].first, blocks[i].second, crop(l, blocks[i].first, blocks[i].second));
    });
  for (auto& t : threads) t.join();
  w.commit();
  check_same_store(dir / "ours.zarr", dir / "theirs.zarr");
}

TEST_CASE("label blocks that are not whole chunks inside the grid are refused as invalid input", "[io][ome-zarr][labels][label-writer]") {
  const fs::path dir = scratch_dir("label_writer_misaligned");
  const LabelVolume l = blob_labels({70, 45, 33}, 40, 6);
  ZarrWriteOptions o;
  o.chunks = {16, 16, 8};
  OmeLabelWriter w(l.grid, DataType::UInt8, dir / "x.zarr", o);
  struct Case {
    Box3 b, e;
  };
  const Case cases[] = {{{8, 0, 0}, {32, 16, 8}},    // begin off the chunk grid
                        {{0, 0, 0}, {30, 16, 8}},    // end off the grid and not at dims
                        {{64, 32, 32}, {72, 45, 33}},  // end beyond dims
                        {{16, 0, 0}, {16, 16, 8}},   // empty
                        {{-16, 0, 0}, {16, 16, 8}}};
  for (const Case& c : cases) {
    ErrorKind kind = ErrorKind::Io;
    const std::size_t n = static_cast<std::size_t>(std::max<int64_t>(0, (c.e[0] - c.b[0]) * (c.e[1] - c.b[1]) * (c.e[2] - c.b[2])));
    const std::string msg = error_of([&] { w.write_region(c.b, c.e, std::vector<uint16_t>(n, 1)); }, &kind);
    INFO(msg);
    CHECK(kind == ErrorKind::InvalidInput);
    CHECK(msg.find("x.zarr") != std::string::npos);
  }
  ErrorKind kind = ErrorKind::Io;
  error_of([&] { w.write_region({0, 0, 0}, {16, 16, 8}, std::vector<uint16_t>(100, 1)); }, &kind);  // wrong size
  CHECK(kind == ErrorKind::InvalidInput);
  kind = ErrorKind::Io;
  error_of([&] { w.write_region({0, 0, 0}, {16, 16, 8}, std::vector<uint16_t>(16 * 16 * 8, 300)); }, &kind);  // > uint8
  CHECK(kind == ErrorKind::InvalidInput);
  std::vector<uint16_t> back(70 * 45 * 33, 7);
  w.read_region({0, 0, 0}, {70, 45, 33}, back);
  CHECK(back == std::vector<uint16_t>(back.size(), 0));  // nothing was written
  w.write_region({64, 32, 32}, {70, 45, 33}, crop(l, {64, 32, 32}, {70, 45, 33}));  // the last chunk, ending at dims
  w.commit();
  kind = ErrorKind::Io;
  error_of([&] { w.write_region({0, 0, 0}, {16, 16, 8}, std::vector<uint16_t>(16 * 16 * 8, 1)); }, &kind);
  CHECK(kind == ErrorKind::InvalidInput);  // after commit()
  kind = ErrorKind::Io;
  error_of([&] { OmeLabelWriter bad(l.grid, DataType::Int16, dir / "y.zarr", o); }, &kind);
  CHECK(kind == ErrorKind::InvalidInput);
  CHECK_FALSE(fs::exists(dir / "y.zarr"));
}

TEST_CASE("a label writer destroyed without commit leaves nothing at the store and no temporary beside it",
          "[io][ome-zarr][labels][label-writer]") {
  const fs::path dir = scratch_dir("label_writer_abandoned");
  const LabelVolume l = blob_labels({40, 30, 20}, 40, 7);
  ZarrWriteOptions o;
  o.chunks = {16, 16, 8};
  {
    OmeLabelWriter w(l.grid, DataType::UInt8, dir / "x.zarr", o);
    w.write_region({0, 0, 0}, {32, 16, 16}, crop(l, {0, 0, 0}, {32, 16, 16}));
    CHECK_FALSE(fs::is_empty(dir));  // the temporary folder beside the store
  }
  CHECK(fs::is_empty(dir));
}

TEST_CASE("a label writer refuses a folder that is not a Zarr store and replaces a Zarr store only at commit",
          "[io][ome-zarr][labels][label-writer]") {
  const fs::path dir = scratch_dir("label_writer_existing");
  const LabelVolume l = blob_labels({40, 30, 20}, 40, 8), old = blob_labels({40, 30, 20}, 40, 9);
  ZarrWriteOptions o;
  o.chunks = {16, 16, 8};
  fs::create_directories(dir / "notzarr.zarr");
  std::ofstream(dir / "notzarr.zarr" / "keep.txt") << "mine";
  ErrorKind kind = ErrorKind::InvalidInput;
  const std::string msg = error_of([&] { OmeLabelWriter w(l.grid, DataType::UInt8, dir / "notzarr.zarr", o); }, &kind);
  INFO(msg);
  CHECK(kind == ErrorKind::Io);
  CHECK(msg.find("not a Zarr store") != std::string::npos);
  CHECK(tree(dir / "notzarr.zarr", false) == std::set<std::string>{"keep.txt"});

  const fs::path store = dir / "x.zarr";
  write_ome_zarr_labels(old, store, o);
  const auto before = tree(dir, false);
  {
    OmeLabelWriter w(l.grid, DataType::UInt8, store, o);
    write_blocks(w, l, {16, 16, 8}, 1);
    const OmeImage img = open_ome_zarr(store, "labels/segmentation");  // still the old store
    CHECK(all_values(img.arrays[0]) == old.data);
  }
  CHECK(tree(dir, false) == before);  // abandoned: the old store as it was, no temporary left
  OmeLabelWriter w(l.grid, DataType::UInt8, store, o);
  write_blocks(w, l, {16, 16, 8}, 2);
  CHECK(all_values(open_ome_zarr(store, "labels/segmentation").arrays[0]) == old.data);
  w.commit();
  CHECK(all_values(open_ome_zarr(store, "labels/segmentation").arrays[0]) == l.data);
  std::set<std::string> top;
  for (const auto& e : fs::directory_iterator(dir)) top.insert(e.path().filename().string());
  CHECK(top == std::set<std::string>{"notzarr.zarr", "x.zarr"});
  write_ome_zarr_labels(l, dir / "theirs.zarr", o);
  check_same_store(store, dir / "theirs.zarr");
}

TEST_CASE("python3-zarr reads every level of a label store written a block at a time", "[io][ome-zarr][labels][label-writer][python]") {
  if (!have_zarr()) HEWMESH_SKIP("python3 with zarr and numcodecs not available (apt install python3-zarr python3-numcodecs)");
  const fs::path dir = scratch_dir("label_writer_python");
  nlohmann::json manifest = nlohmann::json::array();
  int n = 0;
  for (DataType t : {DataType::UInt8, DataType::UInt16})
    for (char sep : {'.', '/'}) {
      const LabelVolume l = blob_labels({45, 38, 27}, t == DataType::UInt8 ? 250 : 700, static_cast<unsigned>(++n));
      ZarrWriteOptions o;
      o.chunks = {16, 8, 8};
      o.dimension_separator = sep;
      o.pyramid_levels = 3;
      const fs::path store = dir / ("store" + std::to_string(n) + ".zarr");
      OmeLabelWriter w(l.grid, t, store, o);
      write_blocks(w, l, {32, 16, 8}, static_cast<unsigned>(n));
      w.commit();
      std::ofstream(store.string() + ".expect", std::ios::binary)
          .write(reinterpret_cast<const char*>(l.data.data()), static_cast<std::streamsize>(l.data.size() * sizeof(uint16_t)));
      const Eigen::Vector3d origin = l.grid.voxel_to_world.block<3, 1>(0, 3);
      manifest.push_back({{"kind", "labels"},
                          {"store", store.string()},
                          {"expect", store.string() + ".expect"},
                          {"dims", l.grid.dims},
                          {"spacing", l.grid.spacing},
                          {"origin", {origin[0], origin[1], origin[2]}},
                          {"dtype", zarr_dtype(t)},
                          {"chunks", o.chunks},
                          {"compressor", compressor_json(zarr_compressor(o.compressor, o.level))},
                          {"separator", std::string(1, sep)},
                          {"levels", 3}});
    }
  std::ofstream(dir / "manifest.json") << manifest.dump(1);
  const fs::path py = fs::path(HEWMESH_SOURCE_DIR) / "tests/engine/io/zarr_python/check_hewmesh_stores.py";
  const std::string cmd = python() + " " + py.string() + " " + (dir / "manifest.json").string() + " > " + (dir / "python.log").string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  INFO(slurp(dir / "python.log"));
  CHECK(rc == 0);
}
