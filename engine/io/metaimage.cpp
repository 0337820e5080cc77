// MetaImage (ITK/VTK MetaIO): a text header of "Key = Value" lines ending with ElementDataFile, then the
// data in the same file (.mha, ElementDataFile = LOCAL) or a named file (.mhd + .raw/.zraw), raw or zlib
// (CompressedData = True). World frame LPS: TransformMatrix lists the direction of each voxel axis in turn
// (ITK's convention), scaled by ElementSpacing, plus Offset; converted to RAS on reading and back on writing.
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

std::optional<DataType> met_type(const std::string& t) {
  static const std::map<std::string, DataType> k = {
      {"MET_UCHAR", DataType::UInt8},  {"MET_CHAR", DataType::Int8},   {"MET_USHORT", DataType::UInt16},
      {"MET_SHORT", DataType::Int16},  {"MET_UINT", DataType::UInt32}, {"MET_INT", DataType::Int32},
      {"MET_FLOAT", DataType::Float32}, {"MET_DOUBLE", DataType::Float64}};
  auto it = k.find(t);
  if (it == k.end()) return std::nullopt;
  return it->second;
}

const char* met_name(DataType t) {
  switch (t) {
    case DataType::UInt8: return "MET_UCHAR";
    case DataType::Int8: return "MET_CHAR";
    case DataType::UInt16: return "MET_USHORT";
    case DataType::Int16: return "MET_SHORT";
    case DataType::UInt32: return "MET_UINT";
    case DataType::Int32: return "MET_INT";
    case DataType::Float32: return "MET_FLOAT";
    case DataType::Float64: return "MET_DOUBLE";
  }
  return "?";
}

struct Header {
  std::map<std::string, std::string> f;  // lower-case key -> value
  const std::string* get(std::initializer_list<const char*> keys) const {
    for (const char* k : keys)
      if (auto it = f.find(k); it != f.end()) return &it->second;
    return nullptr;
  }
};

Header read_fields(FileReader& in) {
  Header h;
  std::string line;
  bool first = true;
  while (in.getline(line, 1 << 16)) {
    std::string_view l = trim(line);
    if (l.empty() || l[0] == '#') continue;
    std::size_t eq = l.find('=');
    if (eq == std::string::npos) {
      if (first) break;  // reported below as not a MetaImage
      fail(ErrorKind::InvalidInput, in.name() + ": malformed MetaImage header line \"" + std::string(l.substr(0, 80)) +
                                        "\"; expected \"Key = Value\"");
    }
    first = false;
    std::string key = to_lower(trim(l.substr(0, eq)));
    h.f[key] = std::string(trim(l.substr(eq + 1)));
    if (key == "elementdatafile") return h;
  }
  if (h.f.empty() || !h.get({"ndims"}))
    fail(ErrorKind::InvalidInput, in.name() + ": not a MetaImage file: expected \"Key = Value\" lines with NDims");
  fail(ErrorKind::InvalidInput, in.name() + ": MetaImage header lacks ElementDataFile (it must be the last line)");
}

std::vector<double> numbers(const std::string& file, const Header& h, const char* key, std::size_t n,
                            bool required) {
  const std::string* v = h.get({key});
  if (!v) {
    if (required) fail(ErrorKind::InvalidInput, file + ": MetaImage header lacks " + std::string(key));
    return {};
  }
  std::vector<double> out;
  for (const auto& t : split_ws(*v)) {
    auto d = parse_double(t);
    if (!d) fail(ErrorKind::InvalidInput, file + ": MetaImage " + key + " \"" + *v + "\" is not a list of numbers");
    out.push_back(*d);
  }
  if (out.size() != n)
    fail(ErrorKind::InvalidInput, file + ": MetaImage " + key + " has " + std::to_string(out.size()) +
                                      " numbers, expected " + std::to_string(n));
  return out;
}

bool boolean(const std::string& file, const Header& h, std::initializer_list<const char*> keys) {
  const std::string* v = h.get(keys);
  if (!v) return false;
  std::string l = to_lower(*v);
  if (l == "true" || l == "1") return true;
  if (l == "false" || l == "0") return false;
  fail(ErrorKind::InvalidInput, file + ": MetaImage " + *keys.begin() + " \"" + *v + "\", expected True or False");
}

}  // namespace

Grid read_metaimage(const fs::path& file, const ReadOptions& opts, VolumeFileInfo& info, VoxelSink& out) {
  FileReader hf(file);
  const std::string name = hf.name();
  Header h = read_fields(hf);
  info.format = "metaimage";
  if (const std::string* ot = h.get({"objecttype"}); ot && to_lower(*ot) != "image")
    fail(ErrorKind::Unsupported, name + ": MetaImage ObjectType " + *ot + " is not supported; expected Image");

  if (!h.get({"ndims"})) fail(ErrorKind::InvalidInput, name + ": MetaImage header lacks NDims");
  auto nd = parse_int(*h.get({"ndims"}));
  if (!nd || *nd < 1 || *nd > 4)
    fail(ErrorKind::Unsupported, name + ": MetaImage NDims " + *h.get({"ndims"}) + " is not supported; expected 1 to 4");
  const std::size_t n = static_cast<std::size_t>(*nd);
  auto ds = numbers(name, h, "dimsize", n, true);
  std::array<int64_t, 3> dims{1, 1, 1};
  for (std::size_t a = 0; a < n; ++a) {
    if (!(ds[a] >= 1) || ds[a] != std::floor(ds[a]) || ds[a] > 9.0e15)
      fail(ErrorKind::InvalidInput, name + ": invalid MetaImage DimSize \"" + *h.get({"dimsize"}) +
                                        "\"; expected integers >= 1");
    if (a < 3) dims[a] = static_cast<int64_t>(ds[a]);
  }
  const int64_t volumes = n == 4 ? static_cast<int64_t>(ds[3]) : 1;
  info.volumes = volumes;
  const int k = pick_volume(name, volumes, opts);
  info.volume_index = k;

  const std::string* et = h.get({"elementtype"});
  if (!et) fail(ErrorKind::InvalidInput, name + ": MetaImage header lacks ElementType");
  auto type = met_type(std::string(trim(*et)));
  if (!type)
    fail(ErrorKind::Unsupported, name + ": MetaImage ElementType " + *et +
                                     " is not supported; expected MET_UCHAR, MET_CHAR, MET_USHORT, MET_SHORT, "
                                     "MET_UINT, MET_INT, MET_FLOAT or MET_DOUBLE");
  info.type = *type;
  if (const std::string* ch = h.get({"elementnumberofchannels"}); ch && parse_int(*ch) != int64_t{1})
    fail(ErrorKind::Unsupported, name + ": MetaImage with " + *ch + " channels per voxel; expected 1");
  info.big_endian = boolean(name, h, {"binarydatabyteordermsb", "elementbyteordermsb"});
  const bool compressed = boolean(name, h, {"compresseddata"});
  info.compressed = compressed;

  // Geometry (LPS in the file).
  const std::size_t sn = std::min<std::size_t>(n, 3);
  auto sp = numbers(name, h, h.get({"elementspacing"}) ? "elementspacing" : "elementsize", n, false);
  auto off = numbers(name, h, h.get({"offset"}) ? "offset" : h.get({"origin"}) ? "origin" : "position", n, false);
  const char* tmk = h.get({"transformmatrix"}) ? "transformmatrix" : h.get({"rotation"}) ? "rotation" : "orientation";
  auto tm = numbers(name, h, tmk, n * n, false);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  for (std::size_t a = 0; a < sn; ++a) {
    double s = sp.empty() ? 1.0 : sp[a];
    for (std::size_t r = 0; r < sn; ++r) {
      double d = tm.empty() ? (a == r ? 1.0 : 0.0) : tm[a * n + r];
      m(static_cast<int>(r), static_cast<int>(a)) = d * s;
    }
    if (!off.empty()) m(static_cast<int>(a), 3) = off[a];
  }
  Grid g;
  g.dims = dims;
  g.voxel_to_world = flip_lps_ras(m);
  g.spacing = column_lengths(g.voxel_to_world);
  check_geometry(name, g);

  // The data.
  const std::string& edf = *h.get({"elementdatafile"});
  std::unique_ptr<FileReader> detached;
  FileReader* src = &hf;
  if (to_lower(edf) != "local") {
    if (to_lower(edf).rfind("list", 0) == 0 || edf.find('%') != std::string::npos)
      fail(ErrorKind::Unsupported, name + ": MetaImage ElementDataFile lists or patterns are not supported; expected "
                                          "LOCAL or one file");
    fs::path p = edf;
    if (p.is_relative()) p = file.parent_path() / p;
    detached = std::make_unique<FileReader>(p, p.string() + " (data file of " + file.filename().string() + ")");
    src = detached.get();
  }
  info.data_file = src->name();
  const uint64_t total = checked_byte_count(name, dims, volumes, *type);
  const uint64_t per_volume = total / static_cast<uint64_t>(volumes);
  int64_t header_size = 0;
  if (const std::string* hs = h.get({"headersize"})) {
    auto v = parse_int(*hs);
    if (!v || *v < -1) fail(ErrorKind::InvalidInput, name + ": MetaImage HeaderSize \"" + *hs + "\", expected >= -1");
    header_size = *v;
  }
  const std::string what = "DimSize " + *h.get({"dimsize"}) + " of " + met_name(*type);
  uint64_t remaining = src->size() - src->position();
  if (!compressed) {
    if (header_size == -1) {
      if (total > remaining)
        fail(ErrorKind::InvalidInput, src->name() + ": truncated: " + what + " needs " + std::to_string(total) +
                                          " bytes, the file has " + std::to_string(remaining));
      src->seek(src->size() - total);
    } else {
      src->skip(static_cast<uint64_t>(header_size), "MetaImage HeaderSize");
      remaining = src->size() - src->position();
      if (total > remaining)
        fail(ErrorKind::InvalidInput, src->name() + ": truncated: " + what + " needs " + std::to_string(total) +
                                          " bytes of voxel data, the file has " + std::to_string(remaining));
    }
  } else if (total > max_inflated_size(remaining)) {
    fail(ErrorKind::InvalidInput, src->name() + ": truncated: " + what + " needs " + std::to_string(total) +
                                      " bytes, more than " + std::to_string(remaining) + " compressed bytes can hold");
  }
  std::unique_ptr<GzipReader> z;
  ByteReader* in = src;
  if (compressed) {
    z = std::make_unique<GzipReader>(*src);
    in = z.get();
  }
  in->skip(per_volume * static_cast<uint64_t>(k), "volume " + std::to_string(k));
  start_voxels(out, name, g, *type, opts);
  VoxelEncoding e;
  e.type = *type;
  e.big_endian = info.big_endian;
  decode_voxels(*in, e, g.voxel_count(), out, what);
  in->skip(per_volume * static_cast<uint64_t>(volumes - 1 - k), "remaining volumes");
  if (header_size != -1) expect_end(*in, total, what);
  return g;
}

void write_metaimage(const VoxelSource& src, const fs::path& file) {
  const Grid& g = *src.grid;
  check_geometry(file.string(), g);
  const bool detached = to_lower(file.extension().string()) == ".mhd";
  const Eigen::Matrix4d m = flip_lps_ras(g.voxel_to_world);
  std::string tm, off, sp;
  for (int a = 0; a < 3; ++a) {
    double s = m.block<3, 1>(0, a).norm();
    sp += fmt::format("{}{}", a ? " " : "", s);
    off += fmt::format("{}{}", a ? " " : "", m(a, 3));
    for (int r = 0; r < 3; ++r) tm += fmt::format("{}{}", a || r ? " " : "", m(r, a) / s);
  }
  auto header = [&](bool compressed, uint64_t csize, const std::string& data) {
    std::string h = "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n";
    h += std::string("CompressedData = ") + (compressed ? "True" : "False") + "\n";
    if (compressed) h += "CompressedDataSize = " + std::to_string(csize) + "\n";
    h += "TransformMatrix = " + tm + "\nOffset = " + off + "\nCenterOfRotation = 0 0 0\n";
    h += "ElementSpacing = " + sp + "\n";
    h += "DimSize = " + std::to_string(g.dims[0]) + " " + std::to_string(g.dims[1]) + " " + std::to_string(g.dims[2]) + "\n";
    h += std::string("ElementType = ") + met_name(src.type) + "\nElementDataFile = " + data + "\n";
    return h;
  };
  if (detached) {
    fs::path data = file;
    data.replace_extension(".zraw");
    uint64_t csize = 0;
    OutputSet pair;  // data first, header last, both or neither
    write_atomic(data, [&](std::ostream& out) { csize = write_voxels(out, src, true, Deflater::Framing::Zlib); });
    write_atomic(file, [&](std::ostream& out) { out << header(true, csize, data.filename().string()); });
    pair.commit();
  } else {
    write_atomic(file, [&](std::ostream& out) {
      out << header(false, 0, "LOCAL");
      write_voxels(out, src, false);
    });
  }
}

}  // namespace hewmesh::io::detail
