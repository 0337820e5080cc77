// The .zarray metadata of a Zarr v2 array: parsing with a clear line for every malformed field, and
// formatting as python3-zarr does (sorted keys, 4-space indent).
#include <hewmesh/error.h>
#include <hewmesh/io/zarr_store.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>

#include "zarr_codecs.h"

namespace hewmesh::io {

using nlohmann::json;

namespace {

// Largest decoded chunk accepted (and written): a chunk is one task's buffer.
constexpr uint64_t kMaxChunkBytes = uint64_t{1} << 30;

[[noreturn]] void bad(const std::string& where, const std::string& what) { fail(ErrorKind::InvalidInput, where + ": " + what); }

std::vector<int64_t> int_list(const json& j, const char* field, int64_t min, const std::string& where) {
  auto it = j.find(field);
  if (it == j.end()) bad(where, std::string("missing \"") + field + "\"");
  if (!it->is_array() || it->empty() || it->size() > 32)
    bad(where, std::string("\"") + field + "\" must be a list of 1 to 32 integers");
  std::vector<int64_t> v;
  for (const auto& e : *it) {
    if (!e.is_number_integer() || (e.is_number_unsigned() && e.get<uint64_t>() > uint64_t(INT64_MAX)) || e.get<int64_t>() < min)
      bad(where, std::string("\"") + field + "\" has " + e.dump() + "; expected integers >= " + std::to_string(min));
    v.push_back(e.get<int64_t>());
  }
  return v;
}

struct DtypeName {
  const char* name;
  DataType type;
};
constexpr DtypeName kDtypes[] = {{"u1", DataType::UInt8},  {"i1", DataType::Int8},    {"u2", DataType::UInt16},
                                 {"i2", DataType::Int16},  {"u4", DataType::UInt32},  {"i4", DataType::Int32},
                                 {"f4", DataType::Float32}, {"f8", DataType::Float64}};

void parse_dtype(const json& j, ZarrArrayMeta& m, const std::string& where) {
  auto it = j.find("dtype");
  if (it == j.end()) bad(where, "missing \"dtype\"");
  if (!it->is_string()) fail(ErrorKind::Unsupported, where + ": dtype " + it->dump() + " is not supported (structured dtype); expected a plain numeric dtype");
  const std::string s = it->get<std::string>();
  if (s.size() == 3 && (s[0] == '<' || s[0] == '>' || s[0] == '|'))
    for (const auto& d : kDtypes)
      if (s.compare(1, 2, d.name) == 0 && (s[0] != '|' || size_of(d.type) == 1)) {
        m.type = d.type;
        m.big_endian = s[0] == '>' && size_of(d.type) > 1;
        return;
      }
  fail(ErrorKind::Unsupported, where + ": dtype \"" + s + "\" is not supported; expected |u1, |i1, <u2, <i2, <u4, <i4, <f4 or <f8 "
                                       "(or > for big-endian)");
}

void parse_fill(const json& j, ZarrArrayMeta& m, const std::string& where) {
  auto it = j.find("fill_value");
  if (it == j.end() || it->is_null()) return;  // null: chunks never written are undefined; read as 0
  const bool floating = m.type == DataType::Float32 || m.type == DataType::Float64;
  if (it->is_string() && floating) {
    const std::string s = it->get<std::string>();
    if (s == "NaN") m.fill_value = std::numeric_limits<double>::quiet_NaN();
    else if (s == "Infinity") m.fill_value = std::numeric_limits<double>::infinity();
    else if (s == "-Infinity") m.fill_value = -std::numeric_limits<double>::infinity();
    else bad(where, "fill_value \"" + s + "\"; expected a number, \"NaN\", \"Infinity\" or \"-Infinity\"");
    return;
  }
  if (!it->is_number()) bad(where, "fill_value " + it->dump() + "; expected a number or null");
  m.fill_value = it->get<double>();
  if (floating) return;
  double lo = 0, hi = 0;
  switch (m.type) {
    case DataType::UInt8: hi = 255; break;
    case DataType::Int8: lo = -128, hi = 127; break;
    case DataType::UInt16: hi = 65535; break;
    case DataType::Int16: lo = -32768, hi = 32767; break;
    case DataType::UInt32: hi = 4294967295.0; break;
    default: lo = -2147483648.0, hi = 2147483647.0; break;
  }
  if (m.fill_value != std::floor(m.fill_value) || m.fill_value < lo || m.fill_value > hi)
    bad(where, "fill_value " + it->dump() + " is not a value of dtype " + zarr_dtype(m.type, m.big_endian));
}

int int_field(const json& c, const char* key, int fallback, const std::string& where) {
  auto it = c.find(key);
  if (it == c.end()) return fallback;
  if (!it->is_number_integer()) bad(where, std::string("compressor \"") + key + "\" " + it->dump() + "; expected an integer");
  return it->get<int>();
}

void parse_compressor(const json& j, ZarrArrayMeta& m, const std::string& where) {
  auto it = j.find("compressor");
  if (it == j.end()) bad(where, "missing \"compressor\" (null for none)");
  if (it->is_null()) return;
  if (!it->is_object() || !it->contains("id") || !(*it)["id"].is_string())
    bad(where, "\"compressor\" must be null or an object with a string \"id\"");
  ZarrCompressor& c = m.compressor;
  c.id = (*it)["id"].get<std::string>();
  if (c.id.empty()) bad(where, "compressor \"id\" is empty");
  c.level = int_field(*it, c.id == "blosc" ? "clevel" : "level", c.id == "blosc" ? 5 : 1, where);
  c.shuffle = int_field(*it, "shuffle", 1, where);
  c.blocksize = int_field(*it, "blocksize", 0, where);
  if (c.id == "blosc") {
    auto cn = it->find("cname");
    if (cn == it->end() || !cn->is_string()) bad(where, "blosc compressor without a string \"cname\"");
    c.cname = cn->get<std::string>();
  }
  detail::check_codec(c, where);
}

void parse_layout(const json& j, ZarrArrayMeta& m, const std::string& where) {
  auto order = j.find("order");
  if (order == j.end()) bad(where, "missing \"order\"");
  if (!order->is_string() || (*order != "C" && *order != "F"))
    fail(ErrorKind::Unsupported, where + ": order " + order->dump() + "; expected \"C\" or \"F\"");
  m.fortran_order = *order == "F";
  auto filters = j.find("filters");
  if (filters != j.end() && !filters->is_null() && !(filters->is_array() && filters->empty())) {
    std::string ids;
    if (filters->is_array())
      for (const auto& f : *filters) ids += (ids.empty() ? "" : ", ") + (f.is_object() && f.contains("id") ? f["id"].dump() : f.dump());
    fail(ErrorKind::Unsupported, where + ": filters are not supported (" + (ids.empty() ? filters->dump() : ids) +
                                     "); expected null");
  }
  auto sep = j.find("dimension_separator");
  if (sep != j.end() && !sep->is_null()) {
    if (!sep->is_string() || (*sep != "." && *sep != "/"))
      bad(where, "dimension_separator " + sep->dump() + "; expected \".\" or \"/\"");
    m.dimension_separator = sep->get<std::string>()[0];
  }
}

void check_sizes(const ZarrArrayMeta& m, const std::string& where) {
  if (m.chunks.size() != m.shape.size())
    bad(where, "\"chunks\" has " + std::to_string(m.chunks.size()) + " entries for a " + std::to_string(m.shape.size()) +
                   "-dimensional shape");
  uint64_t total = m.item_size(), chunk = m.item_size();
  for (std::size_t a = 0; a < m.shape.size(); ++a) {
    if (m.shape[a] > 0 && __builtin_mul_overflow(total, static_cast<uint64_t>(m.shape[a]), &total))
      bad(where, "shape " + json(m.shape).dump() + ": the byte count overflows 64 bits");
    if (__builtin_mul_overflow(chunk, static_cast<uint64_t>(m.chunks[a]), &chunk) || chunk > kMaxChunkBytes)
      bad(where, "chunks " + json(m.chunks).dump() + ": a chunk of more than 1 GiB is not supported");
  }
}

}  // namespace

int64_t ZarrArrayMeta::chunk_elements() const {
  int64_t n = 1;
  for (int64_t c : chunks) n *= c;
  return n;
}

std::vector<int64_t> ZarrArrayMeta::chunk_grid() const {
  std::vector<int64_t> g(shape.size());
  for (std::size_t a = 0; a < shape.size(); ++a) g[a] = (shape[a] + chunks[a] - 1) / chunks[a];
  return g;
}

std::string zarr_dtype(DataType t, bool big_endian) {
  for (const auto& d : kDtypes)
    if (d.type == t) return std::string(size_of(t) == 1 ? "|" : big_endian ? ">" : "<") + d.name;
  return "?";
}

ZarrArrayMeta parse_zarray(std::string_view text, const std::string& where) {
  json j = json::parse(text.begin(), text.end(), nullptr, false);
  if (j.is_discarded()) bad(where, "not valid JSON");
  if (!j.is_object()) bad(where, "expected a JSON object");
  auto fmt = j.find("zarr_format");
  if (fmt == j.end() || !fmt->is_number_integer() || *fmt != 2)
    fail(ErrorKind::Unsupported, where + ": zarr_format " + (fmt == j.end() ? std::string("missing") : fmt->dump()) +
                                     "; expected 2 (Zarr v2)");
  ZarrArrayMeta m;
  m.shape = int_list(j, "shape", 0, where);
  m.chunks = int_list(j, "chunks", 1, where);
  parse_dtype(j, m, where);
  check_sizes(m, where);
  parse_fill(j, m, where);
  parse_layout(j, m, where);
  parse_compressor(j, m, where);
  return m;
}

std::string format_zarray(const ZarrArrayMeta& m) {
  json j;
  j["zarr_format"] = 2;
  j["shape"] = m.shape;
  j["chunks"] = m.chunks;
  j["dtype"] = zarr_dtype(m.type, m.big_endian);
  const bool floating = m.type == DataType::Float32 || m.type == DataType::Float64;
  if (std::isnan(m.fill_value)) j["fill_value"] = "NaN";
  else if (std::isinf(m.fill_value)) j["fill_value"] = m.fill_value > 0 ? "Infinity" : "-Infinity";
  else if (floating) j["fill_value"] = m.fill_value;
  else j["fill_value"] = static_cast<int64_t>(m.fill_value);
  j["order"] = m.fortran_order ? "F" : "C";
  j["filters"] = nullptr;
  j["dimension_separator"] = std::string(1, m.dimension_separator);
  const ZarrCompressor& c = m.compressor;
  if (c.id.empty()) j["compressor"] = nullptr;
  else if (c.id == "blosc")
    j["compressor"] = {{"id", "blosc"}, {"cname", c.cname}, {"clevel", c.level}, {"shuffle", c.shuffle}, {"blocksize", c.blocksize}};
  else j["compressor"] = {{"id", c.id}, {"level", c.level}};
  return j.dump(4) + "\n";
}

ZarrCompressor zarr_compressor(ZarrCodec codec, int level) {
  ZarrCompressor c;
  switch (codec) {
    case ZarrCodec::None: return c;
    case ZarrCodec::Zlib: c.id = "zlib"; break;
    case ZarrCodec::Gzip: c.id = "gzip"; break;
    case ZarrCodec::Zstd: c.id = "zstd"; break;
    case ZarrCodec::BloscLz4: c.id = "blosc", c.cname = "lz4"; break;
    case ZarrCodec::BloscZstd: c.id = "blosc", c.cname = "zstd"; break;
  }
  if (c.id == "blosc") {
    c.level = level >= 0 ? level : 5;
    c.shuffle = 1;
  } else {
    c.level = level >= 0 ? level : 1;
  }
  return c;
}

std::string describe(const ZarrCompressor& c) {
  if (c.id.empty()) return "none";
  if (c.id != "blosc") return c.id + " level " + std::to_string(c.level);
  static const char* shuffles[] = {"none", "byte", "bit"};
  return "blosc " + c.cname + " clevel " + std::to_string(c.level) + " shuffle " +
         (c.shuffle >= 0 && c.shuffle <= 2 ? shuffles[c.shuffle] : "auto");
}

}  // namespace hewmesh::io
