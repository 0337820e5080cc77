// NIfTI-1 / NIfTI-2 / Analyze 7.5 through niftilib: niftilib interprets the header (byte order, qform
// quaternion, sform, units) and builds the headers we write; the voxel data is streamed by byte_reader so
// that a volume costs its float array plus one chunk, and every failure is a typed error naming the file.
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/io/nifti_io.h>

#include <nifti2_io.h>

#include <cmath>
#include <cstring>
#include <memory>

#include "byte_reader.h"
#include "formats.h"

namespace hewmesh::io {

namespace fs = std::filesystem;
using namespace detail;

namespace {

struct NimDeleter {
  void operator()(nifti_image* p) const { nifti_image_free(p); }
};
using NimPtr = std::unique_ptr<nifti_image, NimDeleter>;

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// foo.img(.gz) -> foo.hdr(.gz) and back (whichever of the plain and .gz names exists, else the plain one);
// empty if `file` does not end in `from`.
fs::path sibling(const fs::path& file, const std::string& from, const std::string& to) {
  const std::string s = file.string();
  const std::string l = lower(s);
  for (const char* gz : {"", ".gz"}) {
    const std::string suf = from + gz;
    if (!ends_with(l, suf)) continue;
    const std::string base = s.substr(0, s.size() - suf.size());
    std::error_code ec;
    if (fs::exists(base + to + ".gz", ec) && !fs::exists(base + to, ec)) return base + to + ".gz";
    return base + to;
  }
  return {};
}

std::optional<DataType> from_nifti(int dt) {
  switch (dt) {
    case DT_UINT8: return DataType::UInt8;
    case DT_INT8: return DataType::Int8;
    case DT_UINT16: return DataType::UInt16;
    case DT_INT16: return DataType::Int16;
    case DT_UINT32: return DataType::UInt32;
    case DT_INT32: return DataType::Int32;
    case DT_FLOAT32: return DataType::Float32;
    case DT_FLOAT64: return DataType::Float64;
    default: return std::nullopt;
  }
}

int to_nifti(DataType t) {
  switch (t) {
    case DataType::UInt8: return DT_UINT8;
    case DataType::Int8: return DT_INT8;
    case DataType::UInt16: return DT_UINT16;
    case DataType::Int16: return DT_INT16;
    case DataType::UInt32: return DT_UINT32;
    case DataType::Int32: return DT_INT32;
    case DataType::Float32: return DT_FLOAT32;
    case DataType::Float64: return DT_FLOAT64;
  }
  return DT_UNKNOWN;
}

Eigen::Matrix4d to_eigen(const nifti_dmat44& m) {
  Eigen::Matrix4d r;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) r(i, j) = m.m[i][j];
  return r;
}

// nibabel's affine: sform if sform_code > 0, else qform if qform_code > 0, else the Analyze "base affine"
// (pixdim scaling, x flipped, centred on the volume).
Eigen::Matrix4d best_affine(const nifti_image& nim) {
  if (nim.sform_code > 0) return to_eigen(nim.sto_xyz);
  if (nim.qform_code > 0) return to_eigen(nim.qto_xyz);
  Eigen::Matrix4d a = Eigen::Matrix4d::Identity();
  const double zoom[3] = {nim.dx, nim.dy, nim.dz};
  const int64_t n[3] = {nim.nx, nim.ny, nim.nz};
  for (int k = 0; k < 3; ++k) {
    double z = zoom[k] != 0 && std::isfinite(zoom[k]) ? zoom[k] : 1.0;
    a(k, k) = z;
    a(k, 3) = -(static_cast<double>(n[k]) - 1.0) / 2.0 * z;
  }
  a.row(0) *= -1.0;
  return a;
}

struct RawHeader {
  int version = 0;  // 1 or 2
  bool swapped = false;
  nifti_1_header h1{};
  nifti_2_header h2{};
  int64_t dim[8]{};
};

RawHeader read_header(ByteReader& in) {
  RawHeader r;
  int32_t sz = 0;
  in.read_exact(&sz, 4, "NIfTI header");
  const int32_t sw = static_cast<int32_t>(__builtin_bswap32(static_cast<uint32_t>(sz)));
  if (sz == 348 || sw == 348) {
    r.version = 1;
    r.swapped = sz != 348;
    std::memcpy(&r.h1, &sz, 4);
    in.read_exact(reinterpret_cast<char*>(&r.h1) + 4, sizeof(nifti_1_header) - 4, "NIfTI-1 header (348 bytes)");
    for (int i = 0; i < 8; ++i) {
      int16_t d = r.h1.dim[i];
      r.dim[i] = r.swapped ? static_cast<int16_t>(__builtin_bswap16(static_cast<uint16_t>(d))) : d;
    }
  } else if (sz == 540 || sw == 540) {
    r.version = 2;
    r.swapped = sz != 540;
    std::memcpy(&r.h2, &sz, 4);
    in.read_exact(reinterpret_cast<char*>(&r.h2) + 4, sizeof(nifti_2_header) - 4, "NIfTI-2 header (540 bytes)");
    for (int i = 0; i < 8; ++i) {
      int64_t d = r.h2.dim[i];
      r.dim[i] = r.swapped ? static_cast<int64_t>(__builtin_bswap64(static_cast<uint64_t>(d))) : d;
    }
  } else {
    fail(ErrorKind::InvalidInput, in.name() + ": not a NIfTI file: header size field is " + std::to_string(sz) +
                                      ", expected 348 (NIfTI-1) or 540 (NIfTI-2)");
  }
  return r;
}

std::string volume_dims_string(const int64_t* dim) {
  std::string s;
  for (int64_t i = 1; i <= std::clamp<int64_t>(dim[0], 1, 7); ++i) {
    if (i > 1) s += 'x';
    s += std::to_string(dim[i]);
  }
  return s;
}

}  // namespace

namespace detail {

Grid read_nifti(const fs::path& file, const ReadOptions& opts, VolumeFileInfo& info, VoxelSink& out) {
  const std::string name = file.string();
  fs::path header_path = file;
  if (fs::path h = sibling(file, ".img", ".hdr"); !h.empty()) header_path = h;

  FileReader hf(header_path);
  const bool hgz = is_gzip_magic(hf.peek(2));
  std::unique_ptr<GzipReader> hz;
  if (hgz) hz = std::make_unique<GzipReader>(hf);
  ByteReader& hin = hgz ? static_cast<ByteReader&>(*hz) : hf;
  RawHeader rh = read_header(hin);

  // Dimensions first (before niftilib "repairs" them): dim[0] in 1..7 and each used dim >= 1.
  if (rh.dim[0] < 1 || rh.dim[0] > 7)
    fail(ErrorKind::InvalidInput, hf.name() + ": invalid NIfTI header: dim[0] = " + std::to_string(rh.dim[0]) +
                                      ", expected 1..7 dimensions");
  for (int64_t i = 1; i <= rh.dim[0]; ++i)
    if (rh.dim[i] < 1)
      fail(ErrorKind::InvalidInput, hf.name() + ": invalid dims " + volume_dims_string(rh.dim) +
                                        " in NIfTI header; expected every dimension >= 1");

  nifti_set_debug_level(0);
  NimPtr nim(rh.version == 1 ? nifti_convert_n1hdr2nim(rh.h1, nullptr) : nifti_convert_n2hdr2nim(rh.h2, nullptr));
  if (!nim) fail(ErrorKind::InvalidInput, hf.name() + ": invalid NIfTI-" + std::to_string(rh.version) + " header");

  auto type = from_nifti(nim->datatype);
  if (!type)
    fail(ErrorKind::Unsupported, hf.name() + ": NIfTI datatype " + std::string(nifti_datatype_string(nim->datatype)) +
                                     " (" + std::to_string(nim->datatype) +
                                     ") is not supported; expected uint8, int8, uint16, int16, uint32, int32, float32 "
                                     "or float64");
  const bool single = nim->nifti_type == NIFTI_FTYPE_NIFTI1_1 || nim->nifti_type == NIFTI_FTYPE_NIFTI2_1;
  info.format = nim->nifti_type == NIFTI_FTYPE_ANALYZE ? "analyze" : rh.version == 1 ? "nifti1" : "nifti2";
  info.type = *type;
  info.big_endian = (nim->byteorder == 2);  // MSB_FIRST
  info.sform_code = nim->sform_code;
  info.qform_code = nim->qform_code;

  std::array<int64_t, 3> dims{nim->nx, nim->ny, nim->nz};
  if (rh.dim[0] < 3) dims[2] = 1;
  if (rh.dim[0] < 2) dims[1] = 1;
  int64_t volumes = 1;
  for (int64_t i = 4; i <= rh.dim[0]; ++i)
    if (__builtin_mul_overflow(volumes, rh.dim[i], &volumes))
      fail(ErrorKind::InvalidInput, hf.name() + ": dims " + volume_dims_string(rh.dim) + " overflow 64 bits");
  const uint64_t total = checked_byte_count(hf.name(), dims, volumes, *type);
  const uint64_t per_volume = total / static_cast<uint64_t>(volumes);
  info.volumes = volumes;
  const int k = pick_volume(name, volumes, opts);
  info.volume_index = k;

  // Where the voxels start.
  const uint64_t header_bytes = rh.version == 1 ? 348 : 540;
  double off = static_cast<double>(nim->iname_offset);
  if (!(off >= 0) || off > 9.0e18)
    fail(ErrorKind::InvalidInput, hf.name() + ": invalid NIfTI vox_offset " + std::to_string(off));
  uint64_t offset = static_cast<uint64_t>(off);
  if (single && offset < header_bytes + 4) offset = header_bytes + 4;

  std::unique_ptr<FileReader> df;
  std::unique_ptr<GzipReader> dz;
  ByteReader* din = &hin;
  bool dgz = hgz;
  uint64_t available = 0;  // bytes (or the deflate bound of them) that can follow `offset`
  if (single) {
    info.data_file = hf.name();
    available = dgz ? max_inflated_size(hf.size()) : hf.size();
    hin.skip(offset - header_bytes, "NIfTI vox_offset " + std::to_string(offset));
    available = available > offset ? available - offset : 0;
  } else {
    fs::path img = sibling(header_path, ".hdr", ".img");
    if (img.empty()) img = fs::path(header_path).replace_extension(".img");
    df = std::make_unique<FileReader>(img, img.string() + " (image file of " + header_path.filename().string() + ")");
    info.data_file = df->name();
    dgz = is_gzip_magic(df->peek(2));
    available = df->size();
    if (dgz) {
      available = max_inflated_size(available);
      dz = std::make_unique<GzipReader>(*df);
      din = dz.get();
    } else {
      din = df.get();
    }
    din->skip(offset, "NIfTI vox_offset " + std::to_string(offset));
    available = available > offset ? available - offset : 0;
  }
  info.compressed = dgz;
  const std::string what = "header dims " + volume_dims_string(rh.dim) + " of " + to_string(*type) + " after offset " +
                           std::to_string(offset);
  if (total > available)
    fail(ErrorKind::InvalidInput, din->name() + ": truncated: " + what + " need " + std::to_string(total) +
                                      " bytes of voxel data, the file " + (dgz ? "can hold at most " : "has ") +
                                      std::to_string(available));

  Grid g;
  g.dims = dims;
  g.voxel_to_world = best_affine(*nim);
  g.spacing = column_lengths(g.voxel_to_world);
  g.sform_code = nim->sform_code;
  g.qform_code = nim->qform_code;
  check_geometry(hf.name(), g);

  VoxelEncoding enc;
  enc.type = *type;
  enc.big_endian = info.big_endian;
  if (std::isfinite(nim->scl_slope) && nim->scl_slope != 0.0) {
    enc.slope = nim->scl_slope;
    enc.inter = std::isfinite(nim->scl_inter) ? nim->scl_inter : 0.0;
  }
  info.scl_slope = enc.slope;
  info.scl_inter = enc.inter;

  din->skip(per_volume * static_cast<uint64_t>(k), "volume " + std::to_string(k));
  start_voxels(out, hf.name(), g, *type, opts);
  decode_voxels(*din, enc, g.voxel_count(), out, what);
  if (dgz) drain(*din);  // verifies the gzip trailer; extra bytes after the voxels are allowed, as nibabel does
  return g;
}

}  // namespace detail

namespace {

void write_nifti_source(const VoxelSource& src, const fs::path& file, const NiftiWriteOptions& opts) {
  if (opts.version != 1 && opts.version != 2)
    fail(ErrorKind::InvalidInput, file.string() + ": NIfTI version must be 1 or 2, got " + std::to_string(opts.version));
  VoxelSource s = src;
  if (opts.type) {
    if (!fits_exactly(s, *opts.type))
      fail(ErrorKind::InvalidInput, file.string() + ": voxel values do not fit the requested type " +
                                        std::string(to_string(*opts.type)));
    s.type = *opts.type;
  }
  const Grid& g = *s.grid;
  check_geometry(file.string(), g);
  const std::string lname = lower(file.filename().string());
  const bool two_files = ends_with(lname, ".hdr") || ends_with(lname, ".hdr.gz");
  const bool gz = ends_with(lname, ".gz");
  if (!two_files && !ends_with(lname, ".nii") && !ends_with(lname, ".nii.gz"))
    fail(ErrorKind::InvalidInput, file.string() + ": NIfTI output must end in .nii, .nii.gz, .hdr or .hdr.gz");

  int64_t dims[8] = {3, g.dims[0], g.dims[1], g.dims[2], 1, 1, 1, 1};
  nifti_set_debug_level(0);
  NimPtr nim(nifti_make_new_nim(dims, to_nifti(s.type), 0));
  if (!nim) fail(ErrorKind::Internal, "niftilib: nifti_make_new_nim failed");
  nifti_dmat44 m;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) m.m[i][j] = g.voxel_to_world(i, j);
  nim->sto_xyz = m;
  nim->sform_code = g.sform_code > 0 ? g.sform_code : NIFTI_XFORM_SCANNER_ANAT;
  nim->qform_code = g.qform_code > 0 ? g.qform_code : nim->sform_code;
  double dx, dy, dz, qfac;
  nifti_dmat44_to_quatern(m, &nim->quatern_b, &nim->quatern_c, &nim->quatern_d, &nim->qoffset_x, &nim->qoffset_y,
                          &nim->qoffset_z, &dx, &dy, &dz, &qfac);
  nim->qfac = qfac;
  nim->dx = nim->pixdim[1] = g.spacing[0];
  nim->dy = nim->pixdim[2] = g.spacing[1];
  nim->dz = nim->pixdim[3] = g.spacing[2];
  nim->xyz_units = NIFTI_UNITS_MM;
  std::snprintf(nim->descrip, sizeof nim->descrip, "hewmesh %s", HEWMESH_VERSION);

  std::string header;
  if (opts.version == 1) {
    nim->nifti_type = two_files ? NIFTI_FTYPE_NIFTI1_2 : NIFTI_FTYPE_NIFTI1_1;
    nifti_1_header h{};
    if (nifti_convert_nim2n1hdr(nim.get(), &h) != 0) fail(ErrorKind::Internal, "niftilib: cannot build NIfTI-1 header");
    h.vox_offset = two_files ? 0.0f : 352.0f;
    std::memcpy(h.magic, two_files ? "ni1\0" : "n+1\0", 4);
    header.assign(reinterpret_cast<const char*>(&h), sizeof h);
  } else {
    nim->nifti_type = two_files ? NIFTI_FTYPE_NIFTI2_2 : NIFTI_FTYPE_NIFTI2_1;
    nifti_2_header h{};
    if (nifti_convert_nim2n2hdr(nim.get(), &h) != 0) fail(ErrorKind::Internal, "niftilib: cannot build NIfTI-2 header");
    h.vox_offset = two_files ? 0 : 544;
    std::memcpy(h.magic, two_files ? "ni2\0\r\n\032\n" : "n+2\0\r\n\032\n", 8);
    header.assign(reinterpret_cast<const char*>(&h), sizeof h);
  }
  header.append(4, '\0');  // no extensions

  auto write_header = [&](std::ostream& out) {
    if (gz) {
      Deflater d(out, Deflater::Framing::Gzip);
      d.write(header.data(), header.size());
      if (!two_files) encode_voxels(s, [&](const void* p, std::size_t n) { d.write(p, n); });
      d.finish();
    } else {
      out.write(header.data(), static_cast<std::streamsize>(header.size()));
      if (!two_files) write_voxels(out, s, false);
    }
  };
  OutputSet pair;  // .hdr/.img: data first, header last, both or neither
  if (two_files) {
    std::string f = file.string();
    std::string img = f.substr(0, f.size() - (gz ? 7 : 4)) + (gz ? ".img.gz" : ".img");
    write_atomic(img, [&](std::ostream& out) { write_voxels(out, s, gz); });
  }
  write_atomic(file, write_header);
  pair.commit();
}

}  // namespace

void write_nifti(const Volume& v, const fs::path& file, const NiftiWriteOptions& opts) {
  write_nifti_source(source_of(v), file, opts);
}

void write_nifti(const LabelVolume& v, const fs::path& file, const NiftiWriteOptions& opts) {
  write_nifti_source(source_of(v), file, opts);
}

void write_nifti(const TypedVolume& v, const fs::path& file, const NiftiWriteOptions& opts) {
  write_nifti_source(source_of(v), file, opts);
}

}  // namespace hewmesh::io
