// The Zarr v2 array layer: every codec and separator round-trips every dtype exactly, regions read the
// same voxels as whole chunks, missing chunks read as fill_value, F order and big-endian chunks are
// rearranged, and malformed metadata or chunks are one clear error naming the store and the key.
#include <hewmesh/error.h>
#include <hewmesh/io/zarr_store.h>

#include <catch2/catch.hpp>

#include <cstring>
#include <fstream>
#include <random>

#include "test_support.h"

using namespace hewmesh;
using namespace hewmesh::io;
using namespace hewmesh::test;

namespace {

ZarrArrayMeta meta_of(std::vector<int64_t> shape, std::vector<int64_t> chunks, DataType t, ZarrCodec c, char sep = '.') {
  ZarrArrayMeta m;
  m.shape = std::move(shape);
  m.chunks = std::move(chunks);
  m.type = t;
  m.compressor = zarr_compressor(c);
  m.dimension_separator = sep;
  return m;
}

// Element i of the test arrays: a pattern that spans the type's range and differs between neighbours.
double pattern(DataType t, int64_t i) {
  switch (t) {
    case DataType::UInt8: return static_cast<double>((i * 37) % 256);
    case DataType::Int8: return static_cast<double>((i * 37) % 256 - 128);
    case DataType::UInt16: return static_cast<double>((i * 7919) % 65536);
    case DataType::Int16: return static_cast<double>((i * 7919) % 65536 - 32768);
    case DataType::UInt32: return static_cast<double>((i * 2654435761LL) % 4294967296LL);
    case DataType::Int32: return static_cast<double>((i * 2654435761LL) % 4294967296LL - 2147483648LL);
    default: return static_cast<double>(i) * 0.25 - 1000.0;
  }
}

// Writes an array whose element at C-order linear index i is pattern(i), chunk by chunk.
ZarrArray write_pattern(const std::filesystem::path& store, const ZarrArrayMeta& m) {
  ZarrArray a = ZarrArray::create(store, "", m);
  const auto& shape = a.meta().shape;
  a.write_all_chunks([&](std::span<const int64_t> chunk, std::span<std::byte> out) {
    ZarrBox b = a.chunk_box(chunk);
    const std::size_t item = a.meta().item_size();
    std::vector<int64_t> p = b.begin;
    const std::size_t n = shape.size();
    for (;;) {
      int64_t lin = 0, local = 0;
      for (std::size_t d = 0; d < n; ++d) {
        lin = lin * shape[d] + p[d];
        local = local * a.meta().chunks[d] + (p[d] - b.begin[d]);
      }
      double v = pattern(m.type, lin);
      convert_elements(DataType::Float64, &v, m.type, out.data() + static_cast<std::size_t>(local) * item, 1);
      std::size_t d = n;
      while (d-- > 0 && ++p[d] == b.end[d]) p[d] = b.begin[d];
      if (d == static_cast<std::size_t>(-1)) break;
    }
  });
  return a;
}

std::vector<double> read_all(const ZarrArray& a) {
  ZarrBox box{std::vector<int64_t>(a.meta().shape.size(), 0), a.meta().shape};
  std::vector<double> out(static_cast<std::size_t>(box.elements()));
  a.read_region(box, DataType::Float64, out.data());
  return out;
}

void write_text(const std::filesystem::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("every codec and separator round-trips every dtype exactly, ragged edge chunks included", "[io][zarr]") {
  auto dir = scratch_dir("zarr_roundtrip");
  const DataType types[] = {DataType::UInt8, DataType::Int8,  DataType::UInt16,  DataType::Int16,
                            DataType::UInt32, DataType::Int32, DataType::Float32, DataType::Float64};
  const ZarrCodec codecs[] = {ZarrCodec::None, ZarrCodec::Zlib, ZarrCodec::Gzip, ZarrCodec::Zstd, ZarrCodec::BloscLz4, ZarrCodec::BloscZstd};
  for (ZarrCodec c : codecs)
    for (DataType t : types)
      for (char sep : {'.', '/'}) {
        const auto store = dir / (std::string(to_string(c)) + "_" + to_string(t) + (sep == '/' ? "_nested" : "_flat") + ".zarr");
        write_pattern(store, meta_of({7, 11, 13}, {3, 4, 5}, t, c, sep));
        const ZarrArray back = ZarrArray::open(store);
        INFO(store.string());
        CHECK(back.meta().type == t);
        CHECK(back.meta().compressor.id == zarr_compressor(c).id);
        CHECK(back.meta().dimension_separator == sep);
        CHECK(std::filesystem::exists(store / (sep == '/' ? "2/2/2" : "2.2.2")));
        const auto v = read_all(back);
        int64_t wrong = 0;
        for (std::size_t i = 0; i < v.size(); ++i) wrong += v[i] != pattern(t, static_cast<int64_t>(i));
        CHECK(wrong == 0);
      }
}

TEST_CASE("a region read gives the same elements as the whole array, for boxes across chunk borders", "[io][zarr]") {
  auto dir = scratch_dir("zarr_region");
  const ZarrArray a = write_pattern(dir / "a.zarr", meta_of({9, 10, 17}, {4, 3, 5}, DataType::Int16, ZarrCodec::BloscLz4));
  std::mt19937 rng(5);
  for (int trial = 0; trial < 40; ++trial) {
    ZarrBox box{{0, 0, 0}, {0, 0, 0}};
    for (int d = 0; d < 3; ++d) {
      std::uniform_int_distribution<int64_t> u(0, a.meta().shape[d] - 1);
      int64_t p = u(rng), q = u(rng);
      box.begin[d] = std::min(p, q);
      box.end[d] = std::max(p, q) + 1;
    }
    std::vector<float> out(static_cast<std::size_t>(box.elements()));
    a.read_region(box, DataType::Float32, out.data());
    int64_t wrong = 0, i = 0;
    for (int64_t z = box.begin[0]; z < box.end[0]; ++z)
      for (int64_t y = box.begin[1]; y < box.end[1]; ++y)
        for (int64_t x = box.begin[2]; x < box.end[2]; ++x, ++i)
          wrong += out[static_cast<std::size_t>(i)] != static_cast<float>(pattern(DataType::Int16, (z * 10 + y) * 17 + x));
    CHECK(wrong == 0);
  }
}

TEST_CASE("one chunk is read and rewritten alone and missing chunks read as fill_value", "[io][zarr]") {
  auto dir = scratch_dir("zarr_chunk");
  ZarrArrayMeta m = meta_of({6, 6}, {4, 4}, DataType::UInt16, ZarrCodec::Zstd);
  m.fill_value = 7;
  const ZarrArray a = ZarrArray::create(dir / "a.zarr", "", m);
  std::vector<uint16_t> chunk(16);
  for (int i = 0; i < 16; ++i) chunk[static_cast<std::size_t>(i)] = static_cast<uint16_t>(100 + i);
  const int64_t idx[] = {1, 0};
  a.write_chunk(idx, std::as_bytes(std::span(chunk)));
  std::vector<uint16_t> back(16);
  a.read_chunk(idx, std::as_writable_bytes(std::span(back)));
  CHECK(back == chunk);
  std::vector<uint16_t> all(36);
  a.read_region({{0, 0}, {6, 6}}, DataType::UInt16, all.data());
  CHECK(all[0] == 7);                   // chunk (0,0) was never written
  CHECK(all[4 * 6 + 0] == 100);         // element (4,0) = chunk (1,0) local (0,0)
  CHECK(all[5 * 6 + 3] == 100 + 4 + 3);  // element (5,3) = local (1,3)
  CHECK(all[5 * 6 + 5] == 7);           // chunk (1,1) missing
}

TEST_CASE("F-order and big-endian chunks read in C order and native byte order", "[io][zarr]") {
  auto dir = scratch_dir("zarr_forder");
  const auto store = dir / "f.zarr";
  std::filesystem::create_directories(store);
  write_text(store / ".zarray", R"({"zarr_format":2,"shape":[2,3],"chunks":[2,3],"dtype":">u2","fill_value":0,
      "order":"F","compressor":null,"filters":null})");
  // Elements a[i][j] = 10*i + j stored first axis fastest, big-endian.
  std::string bytes;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 2; ++i) bytes += {char(0), char(10 * i + j)};
  write_text(store / "0.0", bytes);
  std::vector<uint16_t> out(6);
  ZarrArray::open(store).read_region({{0, 0}, {2, 3}}, DataType::UInt16, out.data());
  CHECK(out == std::vector<uint16_t>{0, 1, 2, 10, 11, 12});
}

TEST_CASE("malformed metadata and chunks are one clear error naming the store and the key", "[io][zarr][errors]") {
  auto dir = scratch_dir("zarr_bad");
  const std::string good = R"({"zarr_format":2,"shape":[4,4],"chunks":[2,2],"dtype":"<u2","fill_value":0,"order":"C","compressor":null,"filters":null})";
  struct Case {
    const char* name;
    std::string zarray;
    const char* phrase;
    ErrorKind kind;
  };
  auto with = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  const Case cases[] = {
      {"json", "{\"zarr_format\":2,", "not valid JSON", ErrorKind::InvalidInput},
      {"format", with("\"zarr_format\":2", "\"zarr_format\":3"), "expected 2", ErrorKind::Unsupported},
      {"dtype", with("<u2", "<c8"), "dtype \"<c8\" is not supported", ErrorKind::Unsupported},
      {"codec", with("\"compressor\":null", "\"compressor\":{\"id\":\"lzma\"}"), "unknown codec 'lzma'", ErrorKind::Unsupported},
      {"blosc", with("\"compressor\":null", "\"compressor\":{\"id\":\"blosc\",\"cname\":\"brotli\"}"), "blosc inner codec 'brotli'",
       ErrorKind::Unsupported},
      {"filters", with("\"filters\":null", "\"filters\":[{\"id\":\"delta\"}]"), "filters are not supported", ErrorKind::Unsupported},
      {"shape", with("[4,4]", "[4,-1]"), "\"shape\" has -1", ErrorKind::InvalidInput},
      {"rank", with("\"chunks\":[2,2]", "\"chunks\":[2]"), "\"chunks\" has 1 entries", ErrorKind::InvalidInput},
      {"overflow", with("[4,4]", "[4294967296,4294967296]"), "overflows 64 bits", ErrorKind::InvalidInput},
      {"bigchunk", with("\"chunks\":[2,2]", "\"chunks\":[100000,100000]"), "more than 1 GiB", ErrorKind::InvalidInput},
      {"fill", with("\"fill_value\":0", "\"fill_value\":70000"), "fill_value 70000", ErrorKind::InvalidInput},
      {"order", with("\"order\":\"C\"", "\"order\":\"K\""), "order \"K\"", ErrorKind::Unsupported},
      {"sep", with("\"filters\":null", "\"filters\":null,\"dimension_separator\":\"-\""), "dimension_separator", ErrorKind::InvalidInput},
  };
  for (const auto& c : cases) {
    DYNAMIC_SECTION(c.name) {
      const auto store = dir / (std::string(c.name) + ".zarr");
      std::filesystem::create_directories(store);
      write_text(store / ".zarray", c.zarray);
      ErrorKind kind = ErrorKind::Internal;
      std::string msg;
      try {
        ZarrArray::open(store);
      } catch (const Error& e) {
        kind = e.kind(), msg = e.what();
      }
      INFO(msg);
      CHECK(kind == c.kind);
      CHECK(msg.find(store.string() + ": .zarray: ") == 0);
      CHECK(msg.find(c.phrase) != std::string::npos);
      CHECK(msg.find('\n') == std::string::npos);
    }
  }
  SECTION("missing .zarray") {
    CHECK_THAT(error_of([&] { ZarrArray::open(dir / "none.zarr"); }), Catch::Contains("none.zarr: .zarray: missing"));
  }
  SECTION("chunks: truncated, wrong size, corrupt") {
    for (ZarrCodec codec : {ZarrCodec::None, ZarrCodec::Zlib, ZarrCodec::Gzip, ZarrCodec::Zstd, ZarrCodec::BloscLz4}) {
      const auto store = dir / (std::string("chunk_") + to_string(codec) + ".zarr");
      const ZarrArray a = write_pattern(store, meta_of({4, 4}, {2, 2}, DataType::UInt16, codec));
      std::vector<uint16_t> out(16);
      std::string bytes;
      {
        std::ifstream in(store / "1.1", std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), {});
      }
      INFO(to_string(codec));
      write_text(store / "1.1", bytes.substr(0, bytes.size() - 3));
      CHECK_THAT(error_of([&] { a.read_region({{0, 0}, {4, 4}}, DataType::UInt16, out.data()); }),
                 Catch::Contains(store.string() + ": 1.1: ") && (Catch::Contains("truncated") || Catch::Contains("corrupt") ||
                                                                  Catch::Contains("decodes to")));
      // A chunk of another array's size: a 2x3 chunk where 2x2 is expected.
      ZarrArray other = write_pattern(dir / (std::string("other_") + to_string(codec) + ".zarr"),
                                      meta_of({2, 3}, {2, 3}, DataType::UInt16, codec));
      std::filesystem::copy_file(other.folder() / "0.0", store / "1.1", std::filesystem::copy_options::overwrite_existing);
      CHECK_THAT(error_of([&] { a.read_region({{0, 0}, {4, 4}}, DataType::UInt16, out.data()); }),
                 Catch::Contains(store.string() + ": 1.1: ") && (Catch::Contains("12 bytes") || Catch::Contains("decodes to more")));
    }
  }
}

TEST_CASE(".zarray text is what python3-zarr writes for the same array", "[io][zarr]") {
  ZarrArrayMeta m = meta_of({5, 6, 7}, {2, 3, 4}, DataType::UInt16, ZarrCodec::BloscLz4);
  const std::string text = format_zarray(m);
  CHECK(text.find("\"compressor\": {\n        \"blocksize\": 0,\n        \"clevel\": 5,\n        \"cname\": \"lz4\",\n"
                  "        \"id\": \"blosc\",\n        \"shuffle\": 1\n    }") != std::string::npos);
  CHECK(text.find("\"dtype\": \"<u2\"") != std::string::npos);
  const ZarrArrayMeta back = parse_zarray(text, "x");
  CHECK(back.shape == m.shape);
  CHECK(back.chunks == m.chunks);
  CHECK(describe(back.compressor) == "blosc lz4 clevel 5 shuffle byte");
}
