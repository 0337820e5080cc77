// NRRD (teem's format, http://teem.sourceforge.net/nrrd/format.html), attached (.nrrd) or detached (.nhdr):
// a text header of "field: value" lines, a blank line, then the data (raw, gzip or ascii encoding), in the
// same file or a `data file`. Geometry comes from `space directions` + `space origin` in the named space
// (LPS, RAS or LAS, converted to RAS), else from `spacings`. Written as LPS with gzip data.
#include <hewmesh/io/atomic_write.h>

#include <fmt/format.h>

#include <cmath>
#include <map>

#include "byte_reader.h"
#include "formats.h"
#include "text_header.h"

namespace hewmesh::io::detail {

namespace fs = std::filesystem;

namespace {

std::optional<DataType> nrrd_type(const std::string& t) {
  static const std::map<std::string, DataType> k = {
      {"uchar", DataType::UInt8},          {"unsigned char", DataType::UInt8},   {"uint8", DataType::UInt8},
      {"uint8_t", DataType::UInt8},        {"signed char", DataType::Int8},      {"int8", DataType::Int8},
      {"int8_t", DataType::Int8},          {"short", DataType::Int16},           {"short int", DataType::Int16},
      {"signed short", DataType::Int16},   {"signed short int", DataType::Int16}, {"int16", DataType::Int16},
      {"int16_t", DataType::Int16},        {"ushort", DataType::UInt16},         {"unsigned short", DataType::UInt16},
      {"unsigned short int", DataType::UInt16}, {"uint16", DataType::UInt16},   {"uint16_t", DataType::UInt16},
      {"int", DataType::Int32},            {"signed int", DataType::Int32},      {"int32", DataType::Int32},
      {"int32_t", DataType::Int32},        {"uint", DataType::UInt32},           {"unsigned int", DataType::UInt32},
      {"uint32", DataType::UInt32},        {"uint32_t", DataType::UInt32},       {"float", DataType::Float32},
      {"double", DataType::Float64}};
  auto it = k.find(t);
  if (it == k.end()) return std::nullopt;
  return it->second;
}

const char* nrrd_name(DataType t) {
  switch (t) {
    case DataType::UInt8: return "uint8";
    case DataType::Int8: return "int8";
    case DataType::UInt16: return "uint16";
    case DataType::Int16: return "int16";
    case DataType::UInt32: return "uint32";
    case DataType::Int32: return "int32";
    case DataType::Float32: return "float";
    case DataType::Float64: return "double";
  }
  return "?";
}

struct Header {
  std::map<std::string, std::string> fields;
  bool has(const std::string& k) const { return fields.count(k) > 0; }
  const std::string* get(std::initializer_list<const char*> names) const {
    for (const char* n : names)
      if (auto it = fields.find(n); it != fields.end()) return &it->second;
    return nullptr;
  }
};

// "(1,0,0) (0,1,0) none" -> vectors (nullopt for "none").
std::vector<std::optional<std::array<double, 3>>> parse_vectors(const std::string& file, const std::string& field,
                                                                 const std::string& s, std::size_t dim) {
  std::vector<std::optional<std::array<double, 3>>> out;
  std::size_t i = 0;
  auto bad = [&](const std::string& why) -> void {
    fail(ErrorKind::InvalidInput, file + ": NRRD field '" + field + "': " + why + " in \"" + s + "\"");
  };
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    if (i >= s.size()) break;
    if (s.compare(i, 4, "none") == 0) {
      out.emplace_back(std::nullopt);
      i += 4;
      continue;
    }
    if (s[i] != '(') bad("expected a vector \"(x,y,z)\" or none");
    std::size_t j = s.find(')', i);
    if (j == std::string::npos) bad("missing ')'");
    std::string inner = s.substr(i + 1, j - i - 1);
    std::array<double, 3> v{};
    std::size_t n = 0, start = 0;
    for (;;) {
      std::size_t comma = inner.find(',', start);
      std::string part = inner.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      auto d = parse_double(part);
      if (!d || n >= 3) bad("expected 3 numbers per vector");
      v[n++] = *d;
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (n != 3) bad("expected 3 numbers per vector");
    out.emplace_back(v);
    i = j + 1;
  }
  if (out.size() != dim) bad("expected " + std::to_string(dim) + " entries");
  return out;
}

// RAS sign of each axis of a named NRRD space.
std::array<double, 3> space_signs(const std::string& file, const std::string& space) {
  std::string s = to_lower(space);
  if (s == "left-posterior-superior" || s == "lps") return {-1, -1, 1};
  if (s == "right-anterior-superior" || s == "ras") return {1, 1, 1};
  if (s == "left-anterior-superior" || s == "las") return {-1, 1, 1};
  fail(ErrorKind::Unsupported, file + ": NRRD space '" + space +
                                   "' is not supported; expected left-posterior-superior, right-anterior-superior or "
                                   "left-anterior-superior");
}

Header read_fields(FileReader& in) {
  Header h;
  std::string line;
  if (!in.getline(line, 4096) || line.rfind("NRRD000", 0) != 0)
    fail(ErrorKind::InvalidInput, in.name() + ": not a NRRD file: expected the magic line NRRD0001..NRRD0005");
  while (in.getline(line)) {
    if (line.empty()) break;  // end of header; attached data follows
    if (line[0] == '#') continue;
    if (line.find(":=") != std::string::npos) continue;  // key/value pair, not a field
    std::size_t c = line.find(": ");
    if (c == std::string::npos)
      fail(ErrorKind::InvalidInput, in.name() + ": malformed NRRD header line \"" + line.substr(0, 80) +
                                        "\"; expected \"field: value\"");
    std::string key = to_lower(trim(line.substr(0, c)));
    h.fields[key] = std::string(trim(line.substr(c + 2)));
  }
  return h;
}

int64_t need_int(const std::string& file, const Header& h, const char* field) {
  const std::string* v = h.get({field});
  if (!v) fail(ErrorKind::InvalidInput, file + ": NRRD header lacks the required field '" + field + "'");
  auto n = parse_int(*v);
  if (!n) fail(ErrorKind::InvalidInput, file + ": NRRD field '" + field + "' is not an integer: \"" + *v + "\"");
  return *n;
}

}  // namespace

Grid read_nrrd(const fs::path& file, const ReadOptions& opts, VolumeFileInfo& info, VoxelSink& out) {
  FileReader hf(file);
  const std::string name = hf.name();
  Header h = read_fields(hf);
  info.format = "nrrd";

  const std::string* tname = h.get({"type"});
  if (!tname) fail(ErrorKind::InvalidInput, name + ": NRRD header lacks the required field 'type'");
  auto type = nrrd_type(to_lower(*tname));
  if (!type)
    fail(ErrorKind::Unsupported, name + ": NRRD type '" + *tname +
                                     "' is not supported; expected int8, uint8, int16, uint16, int32, uint32, float or "
                                     "double");
  info.type = *type;

  const int64_t dim = need_int(name, h, "dimension");
  if (dim < 1 || dim > 4)
    fail(ErrorKind::Unsupported, name + ": NRRD dimension " + std::to_string(dim) + " is not supported; expected 1 to 4");
  const std::string* sizes_s = h.get({"sizes"});
  if (!sizes_s) fail(ErrorKind::InvalidInput, name + ": NRRD header lacks the required field 'sizes'");
  auto sizes_tok = split_ws(*sizes_s);
  if (static_cast<int64_t>(sizes_tok.size()) != dim)
    fail(ErrorKind::InvalidInput, name + ": NRRD 'sizes' has " + std::to_string(sizes_tok.size()) +
                                      " numbers, expected 'dimension' = " + std::to_string(dim));
  std::vector<int64_t> sizes;
  for (const auto& t : sizes_tok) {
    auto n = parse_int(t);
    if (!n) fail(ErrorKind::InvalidInput, name + ": NRRD 'sizes' is not a list of integers: \"" + *sizes_s + "\"");
    sizes.push_back(*n);
  }
  std::array<int64_t, 3> dims{1, 1, 1};
  for (int64_t i = 0; i < std::min<int64_t>(dim, 3); ++i) dims[static_cast<std::size_t>(i)] = sizes[static_cast<std::size_t>(i)];
  for (int64_t s : sizes)
    if (s < 1)
      fail(ErrorKind::InvalidInput, name + ": invalid NRRD sizes \"" + *sizes_s + "\"; expected every size >= 1");
  const int64_t volumes = dim == 4 ? sizes[3] : 1;
  info.volumes = volumes;
  const int k = pick_volume(name, volumes, opts);
  info.volume_index = k;

  // Geometry, in the file's space, then to RAS.
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  std::array<double, 3> signs{1, 1, 1};
  if (const std::string* sp = h.get({"space"})) signs = space_signs(name, *sp);
  if (const std::string* sd = h.get({"space directions"})) {
    auto vecs = parse_vectors(name, "space directions", *sd, static_cast<std::size_t>(dim));
    for (int64_t a = 0; a < dim; ++a) {
      const auto& v = vecs[static_cast<std::size_t>(a)];
      if (a < 3 && !v)
        fail(ErrorKind::Unsupported, name + ": NRRD axis " + std::to_string(a) +
                                         " is not spatial ('none' in space directions); expected a 3D scalar image "
                                         "with spatial axes first");
      if (a == 3 && v) fail(ErrorKind::Unsupported, name + ": NRRD with 4 spatial axes is not supported");
      if (a < 3)
        for (int r = 0; r < 3; ++r) m(r, a) = (*v)[static_cast<std::size_t>(r)];
    }
  } else if (const std::string* sp = h.get({"spacings"})) {
    auto tok = split_ws(*sp);
    if (static_cast<int64_t>(tok.size()) != dim)
      fail(ErrorKind::InvalidInput, name + ": NRRD 'spacings' has " + std::to_string(tok.size()) +
                                        " numbers, expected " + std::to_string(dim));
    for (int64_t a = 0; a < std::min<int64_t>(dim, 3); ++a) {
      auto d = parse_double(tok[static_cast<std::size_t>(a)]);
      if (!d) fail(ErrorKind::InvalidInput, name + ": NRRD 'spacings' is not a list of numbers: \"" + *sp + "\"");
      m(a, a) = std::isnan(*d) ? 1.0 : *d;
    }
  }
  if (const std::string* so = h.get({"space origin"})) {
    auto o = parse_vectors(name, "space origin", *so, 1);
    if (!o[0]) fail(ErrorKind::InvalidInput, name + ": NRRD 'space origin' must be a vector \"(x,y,z)\"");
    for (int r = 0; r < 3; ++r) m(r, 3) = (*o[0])[static_cast<std::size_t>(r)];
  }
  for (int r = 0; r < 3; ++r) m.row(r) *= signs[static_cast<std::size_t>(r)];
  Grid g;
  g.dims = dims;
  g.voxel_to_world = m;
  g.spacing = column_lengths(m);
  check_geometry(name, g);

  // Encoding and where the data is.
  std::string enc = to_lower(h.get({"encoding"}) ? *h.get({"encoding"}) : std::string());
  if (enc.empty()) fail(ErrorKind::InvalidInput, name + ": NRRD header lacks the required field 'encoding'");
  const bool gz = enc == "gzip" || enc == "gz";
  const bool ascii = enc == "ascii" || enc == "text" || enc == "txt";
  if (!gz && !ascii && enc != "raw")
    fail(ErrorKind::Unsupported, name + ": NRRD encoding '" + enc + "' is not supported; expected raw, gzip or ascii");
  info.compressed = gz;
  if (const std::string* e = h.get({"endian"})) {
    std::string el = to_lower(*e);
    if (el != "little" && el != "big")
      fail(ErrorKind::InvalidInput, name + ": NRRD endian '" + *e + "', expected little or big");
    info.big_endian = el == "big";
  }
  const uint64_t total = checked_byte_count(name, dims, volumes, *type);
  const uint64_t per_volume = total / static_cast<uint64_t>(volumes);

  std::unique_ptr<FileReader> detached;
  FileReader* src = &hf;
  if (const std::string* df = h.get({"data file", "datafile"})) {
    if (df->rfind("LIST", 0) == 0 || df->find('%') != std::string::npos || split_ws(*df).size() > 1)
      fail(ErrorKind::Unsupported, name + ": NRRD data file lists or patterns are not supported; expected one file");
    fs::path p = *df;
    if (p.is_relative()) p = file.parent_path() / p;
    detached = std::make_unique<FileReader>(p, p.string() + " (data file of " + file.filename().string() + ")");
    src = detached.get();
  }
  info.data_file = src->name();
  int64_t line_skip = h.has("line skip") || h.has("lineskip") ? need_int(name, h, h.has("line skip") ? "line skip" : "lineskip") : 0;
  int64_t byte_skip = h.has("byte skip") || h.has("byteskip") ? need_int(name, h, h.has("byte skip") ? "byte skip" : "byteskip") : 0;
  if (line_skip < 0 || byte_skip < -1)
    fail(ErrorKind::InvalidInput, name + ": NRRD 'line skip' must be >= 0 and 'byte skip' >= -1");
  std::string skipped;
  for (int64_t i = 0; i < line_skip; ++i)
    if (!src->getline(skipped, 1 << 30))
      fail(ErrorKind::InvalidInput, src->name() + ": truncated: NRRD 'line skip' " + std::to_string(line_skip) +
                                        " passes the end of the file");
  const uint64_t remaining = src->size() - src->position();
  if (byte_skip == -1) {
    if (gz || ascii) fail(ErrorKind::InvalidInput, name + ": NRRD 'byte skip: -1' needs raw encoding");
    if (total > remaining)
      fail(ErrorKind::InvalidInput, src->name() + ": truncated: NRRD sizes need " + std::to_string(total) +
                                        " bytes of data, the file has " + std::to_string(remaining));
    src->seek(src->size() - total);
  }
  const std::string what = "NRRD sizes " + *sizes_s + " of " + to_string(*type);
  if (!gz && !ascii && byte_skip >= 0) {
    if (static_cast<uint64_t>(byte_skip) > remaining || total > remaining - static_cast<uint64_t>(byte_skip))
      fail(ErrorKind::InvalidInput, src->name() + ": truncated: " + what + " need " + std::to_string(total) +
                                        " bytes of data, the file has " +
                                        std::to_string(remaining > static_cast<uint64_t>(byte_skip) ? remaining - static_cast<uint64_t>(byte_skip) : 0));
  }
  if (gz && total + static_cast<uint64_t>(std::max<int64_t>(byte_skip, 0)) > max_inflated_size(remaining))
    fail(ErrorKind::InvalidInput, src->name() + ": truncated: " + what + " need " + std::to_string(total) +
                                      " bytes of data, more than " + std::to_string(remaining) +
                                      " gzip bytes can hold");
  if (ascii) {
    // Whitespace-separated numbers (commas allowed); bounded by the file size before allocating.
    if (g.voxel_count() * volumes > static_cast<int64_t>(remaining / 2 + 1))
      fail(ErrorKind::InvalidInput, src->name() + ": truncated: " + what + " need " +
                                        std::to_string(g.voxel_count() * volumes) + " numbers, the file is too short");
    start_voxels(out, name, g, *type, opts);
    std::string line;
    int64_t index = 0, want_begin = g.voxel_count() * k, want_end = want_begin + g.voxel_count();
    while (index < want_end && src->getline(line, 1 << 30)) {
      for (char& c : line)
        if (c == ',') c = ' ';
      for (const auto& t : split_ws(line)) {
        auto d = parse_double(t);
        if (!d) fail(ErrorKind::InvalidInput, src->name() + ": NRRD ascii data: \"" + t.substr(0, 40) + "\" is not a number");
        if (index >= want_begin && index < want_end) append_value(out, *d, *type, src->name());
        ++index;
      }
    }
    if (index < want_end)
      fail(ErrorKind::InvalidInput, src->name() + ": truncated: " + what + " need " + std::to_string(want_end) +
                                        " numbers, got " + std::to_string(index));
  } else {
    std::unique_ptr<GzipReader> z;
    ByteReader* in = src;
    if (gz) {
      z = std::make_unique<GzipReader>(*src);
      in = z.get();
    }
    if (byte_skip > 0) in->skip(static_cast<uint64_t>(byte_skip), "NRRD 'byte skip'");
    in->skip(per_volume * static_cast<uint64_t>(k), "volume " + std::to_string(k));
    start_voxels(out, name, g, *type, opts);
    VoxelEncoding e;
    e.type = *type;
    e.big_endian = info.big_endian;
    decode_voxels(*in, e, g.voxel_count(), out, what);
    in->skip(per_volume * static_cast<uint64_t>(volumes - 1 - k), "remaining volumes");
    if (byte_skip != -1) expect_end(*in, total, what);
  }
  return g;
}

void write_nrrd(const VoxelSource& src, const fs::path& file) {
  const Grid& g = *src.grid;
  check_geometry(file.string(), g);
  const bool detached = to_lower(file.extension().string()) == ".nhdr";
  const Eigen::Matrix4d m = flip_lps_ras(g.voxel_to_world);
  auto vec = [&](int c) {
    return fmt::format("({},{},{})", m(0, c), m(1, c), m(2, c));
  };
  std::string header = "NRRD0004\n# written by hewmesh " HEWMESH_VERSION "\n";
  header += std::string("type: ") + nrrd_name(src.type) + "\n";
  header += "dimension: 3\nspace: left-posterior-superior\n";
  header += "sizes: " + std::to_string(g.dims[0]) + " " + std::to_string(g.dims[1]) + " " + std::to_string(g.dims[2]) + "\n";
  header += "space directions: " + vec(0) + " " + vec(1) + " " + vec(2) + "\n";
  header += "kinds: domain domain domain\nendian: little\nencoding: gzip\n";
  header += "space origin: " + vec(3) + "\n";
  if (detached) {
    fs::path data = file;
    data.replace_extension(".raw.gz");
    header += "data file: " + data.filename().string() + "\n";
    OutputSet pair;  // data first, header last, both or neither
    write_atomic(data, [&](std::ostream& out) { write_voxels(out, src, true); });
    write_atomic(file, [&](std::ostream& out) { out << header; });
    pair.commit();
  } else {
    header += "\n";
    write_atomic(file, [&](std::ostream& out) {
      out << header;
      write_voxels(out, src, true);
    });
  }
}

}  // namespace hewmesh::io::detail
