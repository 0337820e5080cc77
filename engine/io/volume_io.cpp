// Format dispatch, label conversion, option parsing and the geometry helpers every format shares.
#include <hewmesh/io/nifti_io.h>
#include <hewmesh/io/ome_zarr.h>
#include <hewmesh/io/volume_io.h>

#include <Eigen/LU>
#include <Eigen/SVD>

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "byte_reader.h"
#include "formats.h"
#include "text_header.h"

namespace hewmesh::io {

namespace fs = std::filesystem;
using namespace detail;

namespace detail {

std::array<double, 3> column_lengths(const Eigen::Matrix4d& m) {
  return {m.block<3, 1>(0, 0).norm(), m.block<3, 1>(0, 1).norm(), m.block<3, 1>(0, 2).norm()};
}

void check_geometry(const std::string& file, const Grid& g) {
  check_dims(file, g.dims, "the header");
  const Eigen::Matrix3d a = g.voxel_to_world.block<3, 3>(0, 0);
  bool finite = g.voxel_to_world.allFinite();
  double det = finite ? a.determinant() : 0.0;
  const auto s = column_lengths(g.voxel_to_world);
  if (!finite || !(std::abs(det) > 1e-12 * s[0] * s[1] * s[2]) || !(s[0] > 0 && s[1] > 0 && s[2] > 0))
    fail(ErrorKind::InvalidInput, file + ": degenerate voxel-to-world transform (zero spacing, parallel axes or "
                                         "non-finite values); expected an invertible 3x3 part");
}

int pick_volume(const std::string& file, int64_t volumes, const ReadOptions& opts) {
  if (opts.volume_index) {
    if (*opts.volume_index < 0 || *opts.volume_index >= volumes)
      fail(ErrorKind::InvalidInput, file + ": --volume " + std::to_string(*opts.volume_index) + " is out of range; the file has " +
                                        std::to_string(volumes) + " volume" + (volumes == 1 ? "" : "s") +
                                        " (0.." + std::to_string(volumes - 1) + ")");
    return *opts.volume_index;
  }
  if (volumes > 1)
    fail(ErrorKind::InvalidInput, file + ": 4D image with " + std::to_string(volumes) +
                                      " volumes; pick one with --volume K (0.." + std::to_string(volumes - 1) + ")");
  return 0;
}

Eigen::Matrix4d flip_lps_ras(const Eigen::Matrix4d& m) {
  Eigen::Matrix4d r = m;
  r.row(0) *= -1.0;
  r.row(1) *= -1.0;
  return r;
}

}  // namespace detail

namespace {

enum class Format { Nifti, Nrrd, MetaImage, Raw, Zarr, Unknown };

Format by_extension(const fs::path& file) {
  std::string n = to_lower(file.filename().string());
  if (n.ends_with(".gz")) n.resize(n.size() - 3);
  auto ext = [&](const char* e) { return n.ends_with(e); };
  if (ext(".nii") || ext(".hdr") || ext(".img")) return Format::Nifti;
  if (ext(".nrrd") || ext(".nhdr")) return Format::Nrrd;
  if (ext(".mha") || ext(".mhd")) return Format::MetaImage;
  if (ext(".raw") || ext(".rawb") || ext(".raws") || ext(".bin")) return Format::Raw;
  fs::path store;
  std::string group;
  if (split_zarr_path(file, store, group)) return Format::Zarr;
  return Format::Unknown;
}

Format by_content(const fs::path& file) {
  FileReader f(file);
  std::string head = f.peek(352);
  if (head.rfind("NRRD000", 0) == 0) return Format::Nrrd;
  if (head.size() >= 4) {
    int32_t sz;
    std::memcpy(&sz, head.data(), 4);
    int32_t sw = static_cast<int32_t>(__builtin_bswap32(static_cast<uint32_t>(sz)));
    if (sz == 348 || sw == 348 || sz == 540 || sw == 540) return Format::Nifti;
  }
  if (is_gzip_magic(head)) return Format::Nifti;  // .nii.gz under another name
  std::string l = to_lower(head);
  if (l.find("ndims") != std::string::npos && l.find('=') != std::string::npos) return Format::MetaImage;
  return Format::Unknown;
}

}  // namespace

namespace {

std::string bytes_string(uint64_t b) {
  const char* units[] = {"KiB", "MiB", "GiB", "TiB"};
  double x = static_cast<double>(b);
  if (x < 1024) return std::to_string(b) + " bytes";
  int u = -1;
  while (x >= 1024 && u < 3) x /= 1024, ++u;
  return fmt::format("{:.1f} {}", x, units[u]);
}

// Reads the grid and the chosen volume's voxels into `out`.
Grid read_any(const fs::path& file, const ReadOptions& opts, VolumeFileInfo& inf, VoxelSink& out, bool labels = false) {
  inf = VolumeFileInfo{};
  Format f = by_extension(file);
  if (f == Format::Unknown) f = opts.raw.dims ? Format::Raw : by_content(file);
  Grid g;
  switch (f) {
    case Format::Nifti: g = read_nifti(file, opts, inf, out); break;
    case Format::Nrrd: g = read_nrrd(file, opts, inf, out); break;
    case Format::MetaImage: g = read_metaimage(file, opts, inf, out); break;
    case Format::Raw: g = read_raw(file, opts, inf, out); break;
    case Format::Zarr: {  // decoded chunk by chunk into floats; a typed sink takes the stored type's values
      Volume z = read_ome_zarr(file, opts, inf, labels);
      g = z.grid;
      if (!out.typed) {
        out.f = std::move(z.data);
      } else {
        out.raw.reserve(z.data.size() * size_of(inf.type));
        for (float x : z.data) append_value(out, x, inf.type, file.string());
      }
      break;
    }
    case Format::Unknown:
      fail(ErrorKind::Unsupported, file.string() + ": unknown volume format; expected .nii, .nii.gz, .hdr/.img, .nrrd, "
                                                   ".nhdr, .mha, .mhd, or headerless raw with --dims and --type");
  }
  inf.orientation = orientation_codes(g.voxel_to_world);
  return g;
}

void refuse_nonfinite(const fs::path& file, int64_t nan, int64_t inf_count, VolumeFileInfo& inf, const ReadOptions& opts) {
  inf.nonfinite = nan + inf_count;
  if (inf.nonfinite > 0 && !opts.allow_nonfinite)
    fail(ErrorKind::InvalidInput, file.string() + ": " + std::to_string(inf.nonfinite) + " voxels are not finite (" +
                                      std::to_string(nan) + " NaN, " + std::to_string(inf_count) +
                                      " Inf); expected finite intensities for segmentation and meshing");
}

template <class T>
T typed_at(const unsigned char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

double typed_value(const unsigned char* p, DataType t) {
  switch (t) {
    case DataType::UInt8: return typed_at<uint8_t>(p);
    case DataType::Int8: return typed_at<int8_t>(p);
    case DataType::UInt16: return typed_at<uint16_t>(p);
    case DataType::Int16: return typed_at<int16_t>(p);
    case DataType::UInt32: return typed_at<uint32_t>(p);
    case DataType::Int32: return typed_at<int32_t>(p);
    case DataType::Float32: return typed_at<float>(p);
    case DataType::Float64: return typed_at<double>(p);
  }
  return 0;
}

}  // namespace

namespace detail {

void check_memory(const std::string& file, const std::array<int64_t, 3>& dims, uint64_t bytes, uint64_t held,
                  const std::string& what, const ReadOptions& opts) {
  const uint64_t limit = opts.max_bytes ? *opts.max_bytes : available_memory();
  if (bytes <= limit && held <= limit - bytes) return;
  fail(ErrorKind::InvalidInput,
       fmt::format("{}: needs {} for {} {}{}, {} {}", file, bytes_string(bytes + held), dims_string(dims), what,
                   held ? fmt::format(" ({} already in use)", bytes_string(held)) : "",
                   opts.max_bytes ? "the memory limit is" : "the machine has", bytes_string(limit) + (opts.max_bytes ? "" : " available")));
}

void start_voxels(VoxelSink& out, const std::string& file, const Grid& g, DataType stored, const ReadOptions& opts) {
  const auto n = static_cast<uint64_t>(g.voxel_count());
  const std::size_t size = out.typed ? size_of(stored) : sizeof(float);
  check_memory(file, g.dims, n * size, 0, std::string(out.typed ? to_string(stored) : "float32") + " voxels", opts);
  // Address space only: pages are touched as the voxels arrive.
  if (out.typed) out.raw.reserve(static_cast<std::size_t>(n) * size);
  else out.f.reserve(static_cast<std::size_t>(n));
}

}  // namespace detail

uint64_t available_memory() {
  if (std::FILE* f = std::fopen("/proc/meminfo", "r")) {
    char line[256];
    unsigned long long kb = 0;
    bool found = false;
    while (!found && std::fgets(line, sizeof line, f)) found = std::sscanf(line, "MemAvailable: %llu kB", &kb) == 1;
    std::fclose(f);
    if (found) return static_cast<uint64_t>(kb) * 1024;
  }
  const long pages = sysconf(_SC_AVPHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  if (pages > 0 && page > 0) return static_cast<uint64_t>(pages) * static_cast<uint64_t>(page);
  return std::numeric_limits<uint64_t>::max();
}

Volume read_volume(const fs::path& file, const ReadOptions& opts, VolumeFileInfo* info) {
  VolumeFileInfo local;
  VolumeFileInfo& inf = info ? *info : local;
  VoxelSink sink;
  Volume v;
  v.grid = read_any(file, opts, inf, sink);
  v.data = std::move(sink.f);
  HEWMESH_ASSERT(static_cast<int64_t>(v.data.size()) == v.grid.voxel_count(), "reader returned a short volume");
  v.source_type = (inf.scl_slope != 1.0 || inf.scl_inter != 0.0) ? DataType::Float32 : inf.type;
  int64_t nan = 0, inf_count = 0;
  for (float x : v.data) {
    nan += std::isnan(x);
    inf_count += std::isinf(x);
  }
  refuse_nonfinite(file, nan, inf_count, inf, opts);
  return v;
}

double TypedVolume::value(int64_t i) const {
  return typed_value(bytes.data() + static_cast<std::size_t>(i) * size_of(type), type);
}

TypedVolume read_volume_typed(const fs::path& file, const ReadOptions& opts, VolumeFileInfo* info) {
  VolumeFileInfo local;
  VolumeFileInfo& inf = info ? *info : local;
  VoxelSink sink;
  sink.typed = true;
  TypedVolume v;
  v.grid = read_any(file, opts, inf, sink);
  v.type = inf.type;
  v.bytes = std::move(sink.raw);
  const int64_t n = v.grid.voxel_count();
  HEWMESH_ASSERT(v.bytes.size() == static_cast<std::size_t>(n) * size_of(v.type), "reader returned a short volume");
  if (inf.scl_slope != 1.0 || inf.scl_inter != 0.0) {  // the scaled values, in float64
    check_memory(file.string(), v.grid.dims, static_cast<uint64_t>(n) * 8, v.bytes.size(), "float64 voxels (scaled)", opts);
    std::vector<unsigned char> scaled(static_cast<std::size_t>(n) * 8);
    for (int64_t i = 0; i < n; ++i) {
      const double x = v.value(i) * inf.scl_slope + inf.scl_inter;
      std::memcpy(scaled.data() + 8 * i, &x, 8);
    }
    v.bytes = std::move(scaled);
    v.type = DataType::Float64;
  }
  int64_t nan = 0, inf_count = 0;
  if (v.type == DataType::Float32 || v.type == DataType::Float64)
    for (int64_t i = 0; i < n; ++i) {
      const double x = v.value(i);
      nan += std::isnan(x);
      inf_count += std::isinf(x);
    }
  refuse_nonfinite(file, nan, inf_count, inf, opts);
  return v;
}

LabelVolume read_labels(const fs::path& file, const ReadOptions& opts) {
  if (by_extension(file) == Format::Zarr) {  // uint8/uint16 label stores straight into uint16, no float copy
    VolumeFileInfo inf;
    LabelVolume direct;
    if (read_ome_zarr_labels_direct(file, opts, inf, direct)) return direct;
  }
  ReadOptions o = opts;
  o.allow_nonfinite = true;  // reported below as non-integer
  VolumeFileInfo inf;
  VoxelSink sink;
  Volume v;
  v.grid = read_any(file, o, inf, sink, true);
  v.data = std::move(sink.f);
  check_memory(file.string(), v.grid.dims, static_cast<uint64_t>(v.grid.voxel_count()) * 2, v.data.size() * sizeof(float),
               "uint16 labels", opts);
  LabelVolume l(v.grid);
  int64_t bad_int = 0, negative = 0, too_big = 0, first = -1;
  float first_value = 0;
  const int64_t n = v.grid.voxel_count();
  for (int64_t i = 0; i < n; ++i) {
    float x = v.data[static_cast<std::size_t>(i)];
    bool ok = true;
    if (!std::isfinite(x) || x != std::floor(x)) ++bad_int, ok = false;
    else if (x < 0) ++negative, ok = false;
    else if (x > 65535) ++too_big, ok = false;
    if (!ok) {
      if (first < 0) first = i, first_value = x;
      continue;
    }
    l.data[static_cast<std::size_t>(i)] = static_cast<uint16_t>(x);
  }
  if (first >= 0) {
    const auto& d = v.grid.dims;
    int64_t x = first % d[0], y = (first / d[0]) % d[1], z = first / (d[0] * d[1]);
    std::string what = bad_int ? std::to_string(bad_int) + " non-integer" : "";
    if (negative) what += (what.empty() ? "" : ", ") + std::to_string(negative) + " negative";
    if (too_big) what += (what.empty() ? "" : ", ") + std::to_string(too_big) + " above 65535";
    fail(ErrorKind::InvalidInput, file.string() + ": not a label image: " + what + " voxel values (first at voxel " +
                                      std::to_string(x) + "," + std::to_string(y) + "," + std::to_string(z) + ": " +
                                      format_double(first_value) + "); expected integers 0..65535");
  }
  return l;
}

namespace {

enum class OutFormat { Nifti, Nrrd, MetaImage, Zarr };

OutFormat out_format(const fs::path& file) {
  std::string n = to_lower(file.filename().string());
  if (n.ends_with(".nii") || n.ends_with(".nii.gz") || n.ends_with(".hdr") || n.ends_with(".hdr.gz")) return OutFormat::Nifti;
  if (n.ends_with(".nrrd") || n.ends_with(".nhdr")) return OutFormat::Nrrd;
  if (n.ends_with(".mha") || n.ends_with(".mhd")) return OutFormat::MetaImage;
  if (n.ends_with(".zarr")) return OutFormat::Zarr;
  fail(ErrorKind::InvalidInput, file.string() + ": unknown output format; expected .nii, .nii.gz, .nrrd, .nhdr, .mha, .mhd or .zarr");
}

}  // namespace

void write_labels(const LabelVolume& labels, const fs::path& file, const WriteOptions& opts) {
  const VoxelSource s = source_of(labels);
  switch (out_format(file)) {
    case OutFormat::Nifti: write_nifti(labels, file); break;
    case OutFormat::Nrrd: write_nrrd(s, file); break;
    case OutFormat::MetaImage: write_metaimage(s, file); break;
    case OutFormat::Zarr: write_ome_zarr_labels(labels, file, opts.zarr); break;
  }
}

void write_volume(const Volume& v, const fs::path& file, const WriteOptions& opts) {
  HEWMESH_ASSERT(static_cast<int64_t>(v.data.size()) == v.grid.voxel_count(), "volume data size != voxel count");
  const VoxelSource s = source_of(v);
  switch (out_format(file)) {
    case OutFormat::Nifti: write_nifti(v, file); break;
    case OutFormat::Nrrd: write_nrrd(s, file); break;
    case OutFormat::MetaImage: write_metaimage(s, file); break;
    case OutFormat::Zarr: write_ome_zarr_image(v, file, opts.zarr); break;
  }
}

void write_volume(const TypedVolume& v, const fs::path& file, std::optional<DataType> type, const WriteOptions& opts) {
  HEWMESH_ASSERT(v.bytes.size() == static_cast<std::size_t>(v.grid.voxel_count()) * size_of(v.type),
                 "typed volume size != voxel count");
  VoxelSource s = source_of(v);
  if (type) {
    if (!fits_exactly(s, *type))
      fail(ErrorKind::InvalidInput, file.string() + ": voxel values do not fit the requested type " + std::string(to_string(*type)) +
                                        " exactly; expected a type that holds every " + to_string(v.type) + " value");
    s.type = *type;
  }
  switch (out_format(file)) {
    case OutFormat::Nifti: write_nifti(v, file, {1, s.type}); break;
    case OutFormat::Nrrd: write_nrrd(s, file); break;
    case OutFormat::MetaImage: write_metaimage(s, file); break;
    case OutFormat::Zarr: {  // the Zarr writer takes float voxels and stores them as source_type
      Volume f;
      f.grid = v.grid;
      f.source_type = s.type;
      f.data.resize(static_cast<std::size_t>(v.grid.voxel_count()));
      for (int64_t i = 0; i < v.grid.voxel_count(); ++i) f.data[static_cast<std::size_t>(i)] = static_cast<float>(v.value(i));
      write_ome_zarr_image(f, file, opts.zarr);
      break;
    }
  }
}

void parse_raw_type(std::string_view s, RawOptions& out) {
  struct Entry {
    const char* name;
    DataType t;
  };
  static const Entry names[] = {{"uint8", DataType::UInt8},     {"int8", DataType::Int8},   {"uint16", DataType::UInt16},
                                {"int16", DataType::Int16},     {"uint32", DataType::UInt32}, {"int32", DataType::Int32},
                                {"float32", DataType::Float32}, {"float64", DataType::Float64}};
  std::string l = to_lower(trim(s));
  bool big = false;
  std::string base = l;
  if (l.ends_with("le") || l.ends_with("be")) {
    big = l.ends_with("be");
    base = l.substr(0, l.size() - 2);
  }
  for (const auto& e : names)
    if (base == e.name) {
      out.type = e.t;
      out.big_endian = big;
      return;
    }
  fail(ErrorKind::InvalidInput, "--type '" + std::string(s) + "' is not a voxel type; expected one of uint8, int8, "
                                "uint16le, uint16be, int16le, int16be, uint32le, uint32be, int32le, int32be, "
                                "float32le, float32be, float64le, float64be");
}

namespace {

std::vector<std::string> split_commas(std::string_view s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    std::size_t c = s.find_first_of(",x", start);
    out.emplace_back(trim(s.substr(start, c == std::string_view::npos ? std::string_view::npos : c - start)));
    if (c == std::string_view::npos) break;
    start = c + 1;
  }
  return out;
}

}  // namespace

std::array<int64_t, 3> parse_dims(std::string_view s) {
  auto parts = split_commas(s);
  std::array<int64_t, 3> d{};
  bool ok = parts.size() == 3;
  for (std::size_t i = 0; ok && i < 3; ++i) {
    auto v = parse_int(parts[i]);
    ok = v && *v >= 1;
    if (ok) d[i] = *v;
  }
  if (!ok) fail(ErrorKind::InvalidInput, "--dims '" + std::string(s) + "': expected three integers >= 1, NX,NY,NZ");
  return d;
}

std::array<double, 3> parse_spacing(std::string_view s) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    std::size_t c = s.find(',', start);
    parts.emplace_back(trim(s.substr(start, c == std::string_view::npos ? std::string_view::npos : c - start)));
    if (c == std::string_view::npos) break;
    start = c + 1;
  }
  std::array<double, 3> d{};
  bool ok = parts.size() == 3;
  for (std::size_t i = 0; ok && i < 3; ++i) {
    auto v = parse_double(parts[i]);
    ok = v && *v > 0 && std::isfinite(*v);
    if (ok) d[i] = *v;
  }
  if (!ok) fail(ErrorKind::InvalidInput, "--spacing '" + std::string(s) + "': expected three positive numbers in mm, SX,SY,SZ");
  return d;
}

std::string orientation_codes(const Eigen::Matrix4d& m) {
  // nibabel's io_orientation: the closest orthogonal matrix to the normalised 3x3 part (polar factor by
  // SVD), then greedily the largest |entry| assigns a world axis to a voxel axis.
  Eigen::Matrix3d a = m.block<3, 3>(0, 0);
  for (int c = 0; c < 3; ++c) {
    double n = a.col(c).norm();
    if (n > 0) a.col(c) /= n;
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
  const char pos[3] = {'R', 'A', 'S'}, neg[3] = {'L', 'P', 'I'};
  std::string codes = "???";
  bool row_used[3] = {false, false, false}, col_used[3] = {false, false, false};
  for (int it = 0; it < 3; ++it) {
    int br = -1, bc = -1;
    double best = -1;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (!row_used[i] && !col_used[j] && std::abs(r(i, j)) > best) best = std::abs(r(i, j)), br = i, bc = j;
    if (br < 0 || !(best > 1e-8)) break;
    row_used[br] = col_used[bc] = true;
    codes[static_cast<std::size_t>(bc)] = r(br, bc) > 0 ? pos[br] : neg[br];
  }
  return codes;
}

int64_t count_nonfinite(const Volume& v) {
  int64_t n = 0;
  for (float x : v.data) n += !std::isfinite(x);
  return n;
}

}  // namespace hewmesh::io
