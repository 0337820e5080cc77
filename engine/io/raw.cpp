// Headerless raw volumes (BrainWeb .rawb/.raws, CT dumps): the caller gives dims, type, byte order and
// spacing (RawOptions); x is fastest. The file (or its gzip stream, for a .gz name or gzip magic) must hold
// exactly nx*ny*nz voxels: a different size means wrong --dims or --type and is refused with both numbers.
#include "byte_reader.h"
#include <cmath>

#include "formats.h"
#include "text_header.h"

namespace hewmesh::io::detail {

namespace fs = std::filesystem;

Grid read_raw(const fs::path& file, const ReadOptions& opts, VolumeFileInfo& info, VoxelSink& out) {
  FileReader f(file);
  const std::string name = f.name();
  const std::string lname = to_lower(file.filename().string());
  const RawOptions& ro = opts.raw;
  std::optional<DataType> type = ro.type;
  if (!type && (lname.ends_with(".rawb") || lname.ends_with(".rawb.gz"))) type = DataType::UInt8;
  if (!ro.dims || !type)
    fail(ErrorKind::InvalidInput, name + ": a headerless raw file needs --dims NX,NY,NZ and --type (for example "
                                         "--dims 181,217,181 --type uint8)");
  const auto dims = *ro.dims;
  check_dims(name, dims, "--dims");
  for (double s : ro.spacing)
    if (!(s > 0) || !std::isfinite(s))
      fail(ErrorKind::InvalidInput, name + ": --spacing must be three positive numbers");
  info.format = "raw";
  info.type = *type;
  info.big_endian = ro.big_endian && size_of(*type) > 1;
  info.data_file = name;
  const uint64_t total = checked_byte_count(name, dims, 1, *type);
  const std::string what = "--dims " + dims_string(dims) + " of " + to_string(*type);
  const bool gz = lname.ends_with(".gz") || is_gzip_magic(f.peek(2));
  info.compressed = gz;
  if (!gz && f.size() != total)
    fail(ErrorKind::InvalidInput, name + ": raw data has " + std::to_string(f.size()) + " bytes but " + what +
                                      " needs " + std::to_string(total) + "; check --dims and --type");
  if (gz && total > max_inflated_size(f.size()))
    fail(ErrorKind::InvalidInput, name + ": raw data: " + what + " needs " + std::to_string(total) + " bytes, more than " +
                                      std::to_string(f.size()) + " gzip bytes can hold; check --dims and --type");

  Grid g = Grid::axis_aligned(dims, ro.spacing);
  start_voxels(out, name, g, *type, opts);
  VoxelEncoding e;
  e.type = *type;
  e.big_endian = info.big_endian;
  if (gz) {
    GzipReader z(f);
    decode_voxels(z, e, g.voxel_count(), out, what);
    expect_end(z, total, what);
  } else {
    decode_voxels(f, e, g.voxel_count(), out, what);
  }
  return g;
}

}  // namespace hewmesh::io::detail
