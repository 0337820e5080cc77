// Zarr v2 arrays on a local file system: the `.zarray` metadata, chunk keys, and chunk-by-chunk reading
// and writing, with every chunk an independent file (https://zarr-specs.readthedocs.io, "Zarr storage
// specification version 2").
//
// An array is N-dimensional (1..32 dims) in Zarr order: axis 0 is the slowest, as numpy's shape. Chunk
// (c0, c1, ...) holds the elements [c_i·chunks_i, (c_i+1)·chunks_i) of each axis and is stored, always
// whole (edge chunks padded), under the key "c0.c1.c2" or "c0/c1/c2" (dimension_separator) below the
// array's folder. A missing chunk file reads as fill_value everywhere.
//
// What is read: dtypes |u1 |i1 and <|> u2 i2 u4 i4 f4 f8; order "C" and "F"; compressors null, zlib,
// gzip, zstd and blosc (any inner codec the system's libblosc has: lz4, lz4hc, blosclz, zlib, zstd,
// snappy; any shuffle); filters null or empty. What is written: little-endian dtypes, order "C", the
// compressors of ZarrCodec. Decoded chunks are in native (little-endian) byte order and C order.
//
// Errors (hewmesh::Error, one line "<store>: <key>: <what was wrong>"): Io for a missing or unreadable
// file, InvalidInput for malformed metadata or chunks (invalid JSON, wrong field types, a shape whose
// element count or a chunk whose byte size overflows 64 bits or exceeds 1 GiB, a chunk that is
// truncated, corrupt or decodes to the wrong size), Unsupported for a valid but unknown dtype, codec,
// order or filter.
#pragma once
#include <hewmesh/io/zarr_options.h>
#include <hewmesh/volume.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace hewmesh::io {

namespace detail {
class ChunkBuffer;
}

// The `compressor` object of a .zarray (numcodecs' configuration). id "" means null (stored raw).
struct ZarrCompressor {
  std::string id;         // "", "zlib", "gzip", "zstd", "blosc"
  int level = 0;          // zlib/gzip/zstd level, blosc clevel
  std::string cname;      // blosc: inner codec ("lz4", "zstd", ...)
  int shuffle = 0;        // blosc: 0 none, 1 byte, 2 bit, -1 auto (bit for 1-byte types, else byte)
  int blocksize = 0;      // blosc: 0 automatic
};

// The compressor object hewmesh writes for a codec and level (-1: the codec's default).
ZarrCompressor zarr_compressor(ZarrCodec codec, int level = -1);
// "blosc lz4 clevel 5 shuffle byte", "zstd level 1", "none".
std::string describe(const ZarrCompressor& c);

struct ZarrArrayMeta {
  std::vector<int64_t> shape;   // elements per axis, Zarr order (slowest first), each >= 0
  std::vector<int64_t> chunks;  // elements per chunk per axis, each >= 1
  DataType type = DataType::UInt8;
  bool big_endian = false;      // stored byte order (dtype '>')
  double fill_value = 0;        // null in the file reads as 0
  bool fortran_order = false;   // order "F": the elements of a chunk are stored first axis fastest
  ZarrCompressor compressor;
  char dimension_separator = '.';

  std::size_t item_size() const { return size_of(type); }
  int64_t chunk_elements() const;  // product of chunks
  // Chunks per axis: ceil(shape / chunks).
  std::vector<int64_t> chunk_grid() const;
};

// Parses the text of a .zarray; `where` names it in messages ("x.zarr: 0/.zarray"). Throws as above.
ZarrArrayMeta parse_zarray(std::string_view json, const std::string& where);
// The .zarray text for `meta` (zarr_format 2, filters null), as python3-zarr writes it.
std::string format_zarray(const ZarrArrayMeta& meta);
// The numpy dtype string of a type: "|u1", "<u2", "<i2", "<f4", ...
std::string zarr_dtype(DataType t, bool big_endian = false);

// A box of elements, Zarr order: [begin_i, end_i) on each axis.
struct ZarrBox {
  std::vector<int64_t> begin, end;
  int64_t elements() const;
};

// One array of a store. Cheap to copy; holds no open file. All member functions are safe to call from
// several threads at once (chunks are read and written independently).
class ZarrArray {
 public:
  // Reads <store>/<array_path>/.zarray. `array_path` is "" for an array at the store's root.
  static ZarrArray open(const std::filesystem::path& store, const std::string& array_path = "");
  // Creates the array's folder and writes its .zarray (atomically); chunks are then written one by one.
  // An existing .zarray there is replaced; existing chunk files are not removed.
  static ZarrArray create(const std::filesystem::path& store, const std::string& array_path, const ZarrArrayMeta& meta);

  const ZarrArrayMeta& meta() const { return meta_; }
  const std::filesystem::path& store() const { return store_; }
  const std::string& array_path() const { return array_path_; }
  std::filesystem::path folder() const;

  // "c0.c1.c2" or "c0/c1/c2" for a chunk index (one entry per axis, within chunk_grid()).
  std::string chunk_key(std::span<const int64_t> chunk) const;
  // Bytes of one decoded chunk: chunk_elements() × item_size().
  std::size_t chunk_bytes() const;
  // The elements chunk `chunk` covers, clipped to the shape.
  ZarrBox chunk_box(std::span<const int64_t> chunk) const;

  // Decodes one whole chunk into out (chunk_bytes() bytes, native byte order, C order over the full chunk
  // shape). A missing chunk file gives fill_value everywhere.
  void read_chunk(std::span<const int64_t> chunk, std::span<std::byte> out) const;
  // Encodes one whole chunk (chunk_bytes() bytes, native byte order, C order) with the array's compressor
  // and writes it atomically (a temporary beside it, then a rename): a reader sees the old chunk or the
  // new one, never a part.
  void write_chunk(std::span<const int64_t> chunk, std::span<const std::byte> data) const;

  // The elements of `box` (inside the shape), converted to `out_type`, in C order over the box, into out
  // (box.elements() × size_of(out_type) bytes). Reads the chunks it touches in parallel, each once.
  void read_region(const ZarrBox& box, DataType out_type, void* out) const;

  // Calls fill(chunk, data) for every chunk, in parallel, with a zeroed buffer of chunk_bytes() to fill
  // (native byte order, C order over the full chunk shape), then writes the chunk as write_chunk does.
  // Each thread holds one chunk at a time.
  using ChunkFill = std::function<void(std::span<const int64_t> chunk, std::span<std::byte> data)>;
  void write_all_chunks(const ChunkFill& fill) const;
  // Calls visit(chunk, data) for every chunk, in parallel, with the chunk decoded as read_chunk does
  // (chunk_bytes(), edge chunks padded with what the file holds there). Each thread holds one chunk at a
  // time; visit must be safe to call from several threads at once.
  using ChunkVisit = std::function<void(std::span<const int64_t> chunk, std::span<const std::byte> data)>;
  void read_all_chunks(const ChunkVisit& visit) const;

  // The "<store>: <key>" prefix of messages about `key` (a path inside the array's folder).
  std::string where(const std::string& key) const;

 private:
  void read_chunk(std::span<const int64_t> chunk, std::span<std::byte> out, detail::ChunkBuffer& stored) const;
  void write_chunk(std::span<const int64_t> chunk, std::span<const std::byte> data, detail::ChunkBuffer& encoded) const;
  std::filesystem::path store_;
  std::string array_path_;
  ZarrArrayMeta meta_;
};

// Converts n elements from one stored type to another (values cast as C++ does; float to integer is the
// caller's business to keep in range).
void convert_elements(DataType from, const void* src, DataType to, void* dst, std::size_t n);

}  // namespace hewmesh::io
