// How volumes are written as OME-Zarr: chunk shape, compressor, chunk-key separator and pyramid depth.
// Used by write_volume / write_labels (volume_io.h) for a path ending in ".zarr" and by the OME-Zarr
// writers (ome_zarr.h). The compressor names are the ones the --compressor option takes.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace hewmesh::io {

// The compressors hewmesh writes (numcodecs ids: null, "zlib", "gzip", "zstd", "blosc" with cname lz4 or
// zstd and byte shuffle).
enum class ZarrCodec { None, Zlib, Gzip, Zstd, BloscLz4, BloscZstd };

struct ZarrWriteOptions {
  // Voxels per chunk along x, y, z (each >= 1; clamped to the volume's dims). Stored in Zarr order (z,y,x).
  std::array<int64_t, 3> chunks{64, 64, 64};
  // Default: python3-zarr's own default compressor, Blosc(cname="lz4", clevel=5, shuffle=SHUFFLE).
  ZarrCodec compressor = ZarrCodec::BloscLz4;
  // Compression level; -1 takes numcodecs' default for the codec: zlib 1, gzip 1, zstd 1, blosc clevel 5.
  int level = -1;
  // Chunk keys "z/y/x" (nested folders, the OME-NGFF layout) or "z.y.x" (Zarr v2's default).
  char dimension_separator = '/';
  // Resolution levels including level 0, each halving every axis (ceil). 0: until every side of the last
  // level is below 64 voxels (or 1 level when level 0 already is).
  int pyramid_levels = 0;
  // Name of the label image written under labels/ by write_labels.
  std::string label_name = "segmentation";
};

// "none", "zlib", "gzip", "zstd", "blosc-lz4", "blosc-zstd"; throws Error(InvalidInput) listing them.
ZarrCodec parse_zarr_codec(std::string_view name);
const char* to_string(ZarrCodec c) noexcept;

// "X,Y,Z" voxels per chunk (integers >= 1); throws Error(InvalidInput) naming --chunks.
std::array<int64_t, 3> parse_chunks(std::string_view s);

// The pyramid depth options.pyramid_levels asks for on a volume of these dims (always >= 1).
int pyramid_level_count(const std::array<int64_t, 3>& dims, int pyramid_levels);

}  // namespace hewmesh::io
