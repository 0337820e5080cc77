// Internal to engine/io: the Zarr v2 chunk codecs (numcodecs' zlib, gzip, zstd and blosc, and none).
// encode_chunk compresses one decoded chunk as numcodecs does (zlib framing for "zlib", gzip framing for
// "gzip", one zstd frame with its content size for "zstd", a blosc1 buffer with the chunk's item size as
// typesize for "blosc"). decode_chunk expands a stored chunk into exactly out.size() bytes.
#pragma once
#include <hewmesh/io/zarr_store.h>

#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace hewmesh::io::detail {

// A growable byte buffer that does not initialise what it allocates (chunk buffers are overwritten
// whole), so one per thread is reused from chunk to chunk without page faults or memsets.
class ChunkBuffer {
 public:
  void resize(std::size_t n) {
    if (n > capacity_) {
      data_ = std::make_unique_for_overwrite<std::byte[]>(n);
      capacity_ = n;
    }
    size_ = n;
  }
  std::byte* data() { return data_.get(); }
  std::size_t size() const { return size_; }
  std::span<std::byte> span() { return {data_.get(), size_}; }
  std::span<const std::byte> view() const { return {data_.get(), size_}; }

 private:
  std::unique_ptr<std::byte[]> data_;
  std::size_t capacity_ = 0, size_ = 0;
};

// Encodes raw into out (resized to the encoded size).
void encode_chunk(const ZarrCompressor& c, std::span<const std::byte> raw, std::size_t item_size, ChunkBuffer& out);

// Throws Error(InvalidInput) "<where>: <what>" for a truncated or corrupt chunk or one that decodes to a
// size other than out.size(), Error(Unsupported) for an unknown codec.
void decode_chunk(const ZarrCompressor& c, std::span<const std::byte> stored, std::span<std::byte> out,
                  const std::string& where);

// Throws Error(Unsupported) naming `where` unless the codec (and blosc inner codec) can be decoded here.
void check_codec(const ZarrCompressor& c, const std::string& where);

}  // namespace hewmesh::io::detail
