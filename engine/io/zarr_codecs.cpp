#include "zarr_codecs.h"

#include <hewmesh/error.h>

#include <blosc.h>
#include <zlib.h>
#include <zstd.h>
#include <zstd_errors.h>

#include <climits>
#include <cstring>
#include <string_view>

namespace hewmesh::io::detail {

namespace {

std::string bytes(std::size_t n) { return std::to_string(n) + (n == 1 ? " byte" : " bytes"); }

[[noreturn]] void bad_chunk(const std::string& where, const std::string& what) {
  fail(ErrorKind::InvalidInput, where + ": " + what);
}

bool blosc_has(const std::string& cname) {
  std::string_view list = blosc_list_compressors();
  std::size_t start = 0;
  while (start <= list.size()) {
    std::size_t comma = list.find(',', start);
    if (list.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start) == cname) return true;
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return false;
}

void deflate_chunk(std::span<const std::byte> raw, int level, bool gzip, ChunkBuffer& out) {
  z_stream z{};
  if (deflateInit2(&z, level, Z_DEFLATED, gzip ? 15 + 16 : 15, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    fail(ErrorKind::Internal, "zlib: deflateInit2 failed");
  out.resize(deflateBound(&z, static_cast<uLong>(raw.size())) + 32);
  z.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(raw.data()));
  z.avail_in = static_cast<uInt>(raw.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  int rc = deflate(&z, Z_FINISH);
  const std::size_t n = z.total_out;
  deflateEnd(&z);
  if (rc != Z_STREAM_END) fail(ErrorKind::Internal, "zlib: deflate did not finish a chunk");
  out.resize(n);
}

// Inflates zlib or gzip (several members too) into exactly out.size() bytes.
void inflate_chunk(std::span<const std::byte> in, std::span<std::byte> out, const std::string& where, const char* name) {
  z_stream z{};
  if (inflateInit2(&z, 15 + 32) != Z_OK) fail(ErrorKind::Internal, "zlib: inflateInit2 failed");
  z.next_in = reinterpret_cast<Bytef*>(const_cast<std::byte*>(in.data()));
  z.avail_in = static_cast<uInt>(in.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  std::string error;
  for (;;) {
    int rc = inflate(&z, Z_FINISH);
    if (rc == Z_STREAM_END) {
      if (z.avail_in == 0) break;
      if (z.avail_out == 0) { error = std::string("decodes to more than ") + bytes(out.size()); break; }
      inflateReset(&z);  // a further gzip member
      continue;
    }
    if (rc == Z_BUF_ERROR && z.avail_in == 0) error = std::string("truncated ") + name + " stream (" + bytes(in.size()) + ")";
    else if (rc == Z_BUF_ERROR) error = std::string("decodes to more than ") + bytes(out.size());
    else error = std::string("corrupt ") + name + " stream (" + (z.msg ? z.msg : "inflate error") + ")";
    break;
  }
  inflateEnd(&z);
  if (!error.empty()) bad_chunk(where, error);
  if (z.avail_out != 0)
    bad_chunk(where, "chunk decodes to " + bytes(out.size() - z.avail_out) + ", expected " + bytes(out.size()));
}

void zstd_chunk(std::span<const std::byte> raw, int level, ChunkBuffer& out) {
  out.resize(ZSTD_compressBound(raw.size()));
  std::size_t n = ZSTD_compress(out.data(), out.size(), raw.data(), raw.size(), level);
  if (ZSTD_isError(n)) fail(ErrorKind::Internal, std::string("zstd: ") + ZSTD_getErrorName(n));
  out.resize(n);
}

void unzstd_chunk(std::span<const std::byte> in, std::span<std::byte> out, const std::string& where) {
  const unsigned long long size = ZSTD_getFrameContentSize(in.data(), in.size());
  if (size == ZSTD_CONTENTSIZE_ERROR) bad_chunk(where, "not a zstd frame (" + bytes(in.size()) + ")");
  const std::size_t frame = ZSTD_findFrameCompressedSize(in.data(), in.size());
  if (ZSTD_isError(frame)) bad_chunk(where, std::string("corrupt or truncated zstd chunk (") + ZSTD_getErrorName(frame) + ")");
  if (frame == in.size() && size != ZSTD_CONTENTSIZE_UNKNOWN && size != out.size())  // one frame: its size is the chunk's
    bad_chunk(where, "chunk decodes to " + bytes(static_cast<std::size_t>(size)) + ", expected " + bytes(out.size()));
  std::size_t n = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
  if (ZSTD_isError(n)) {
    if (ZSTD_getErrorCode(n) == ZSTD_error_dstSize_tooSmall)
      bad_chunk(where, "chunk decodes to more than " + bytes(out.size()));
    bad_chunk(where, std::string("corrupt or truncated zstd chunk (") + ZSTD_getErrorName(n) + ")");
  }
  if (n != out.size()) bad_chunk(where, "chunk decodes to " + bytes(n) + ", expected " + bytes(out.size()));
}

void blosc_chunk(const ZarrCompressor& c, std::span<const std::byte> raw, std::size_t item_size, ChunkBuffer& out) {
  if (raw.size() > static_cast<std::size_t>(BLOSC_MAX_BUFFERSIZE))
    fail(ErrorKind::Unsupported, "blosc: a chunk of " + bytes(raw.size()) + " exceeds blosc's 2 GiB limit");
  const int shuffle = c.shuffle >= 0 ? c.shuffle : (item_size == 1 ? BLOSC_BITSHUFFLE : BLOSC_SHUFFLE);
  out.resize(raw.size() + BLOSC_MAX_OVERHEAD);
  int n = blosc_compress_ctx(c.level, shuffle, item_size, raw.size(), raw.data(), out.data(), out.size(),
                             c.cname.c_str(), static_cast<std::size_t>(c.blocksize), 1);
  if (n <= 0) fail(ErrorKind::Internal, "blosc: compression with " + c.cname + " failed (" + std::to_string(n) + ")");
  out.resize(static_cast<std::size_t>(n));
}

void unblosc_chunk(std::span<const std::byte> in, std::span<std::byte> out, const std::string& where) {
  if (in.size() < BLOSC_MIN_HEADER_LENGTH)
    bad_chunk(where, "truncated blosc chunk: " + bytes(in.size()) + ", less than its 16-byte header");
  std::size_t nbytes = 0, cbytes = 0, block = 0;
  blosc_cbuffer_sizes(in.data(), &nbytes, &cbytes, &block);
  if (cbytes > in.size()) bad_chunk(where, "truncated blosc chunk: header says " + bytes(cbytes) + ", file has " + bytes(in.size()));
  if (blosc_cbuffer_validate(in.data(), in.size(), &nbytes) != 0) bad_chunk(where, "corrupt blosc chunk header");
  if (nbytes != out.size()) bad_chunk(where, "chunk decodes to " + bytes(nbytes) + ", expected " + bytes(out.size()));
  int n = blosc_decompress_ctx(in.data(), out.data(), out.size(), 1);
  if (n < 0 || static_cast<std::size_t>(n) != out.size()) {
    const char* lib = blosc_cbuffer_complib(in.data());
    if (lib && !blosc_has(std::string_view(lib) == "LZ4" ? "lz4" : std::string(lib)))
      fail(ErrorKind::Unsupported, where + ": blosc inner codec " + lib + " is not in this libblosc");
    bad_chunk(where, "corrupt blosc chunk (decompression failed)");
  }
}

}  // namespace

void check_codec(const ZarrCompressor& c, const std::string& where) {
  if (c.id.empty() || c.id == "zlib" || c.id == "gzip" || c.id == "zstd") return;
  if (c.id == "blosc") {
    if (!blosc_has(c.cname))
      fail(ErrorKind::Unsupported, where + ": blosc inner codec '" + c.cname + "' is not supported; expected one of " +
                                       blosc_list_compressors());
    return;
  }
  fail(ErrorKind::Unsupported, where + ": unknown codec '" + c.id + "'; expected null, zlib, gzip, zstd or blosc");
}

void encode_chunk(const ZarrCompressor& c, std::span<const std::byte> raw, std::size_t item_size, ChunkBuffer& out) {
  if (c.id.empty()) {
    out.resize(raw.size());
    std::memcpy(out.data(), raw.data(), raw.size());
  } else if (c.id == "zlib" || c.id == "gzip") {
    deflate_chunk(raw, c.level, c.id == "gzip", out);
  } else if (c.id == "zstd") {
    zstd_chunk(raw, c.level, out);
  } else if (c.id == "blosc") {
    blosc_chunk(c, raw, item_size, out);
  } else {
    fail(ErrorKind::Unsupported, "cannot write codec '" + c.id + "'");
  }
}

void decode_chunk(const ZarrCompressor& c, std::span<const std::byte> stored, std::span<std::byte> out,
                  const std::string& where) {
  if (c.id.empty()) {
    if (stored.size() < out.size()) bad_chunk(where, "truncated chunk: " + bytes(stored.size()) + ", expected " + bytes(out.size()));
    if (stored.size() > out.size()) bad_chunk(where, "chunk has " + bytes(stored.size()) + ", expected " + bytes(out.size()));
    std::memcpy(out.data(), stored.data(), out.size());
  } else if (c.id == "zlib" || c.id == "gzip") {
    if (stored.size() > UINT_MAX) bad_chunk(where, "chunk of " + bytes(stored.size()) + " is too large");
    inflate_chunk(stored, out, where, c.id.c_str());
  } else if (c.id == "zstd") {
    unzstd_chunk(stored, out, where);
  } else if (c.id == "blosc") {
    unblosc_chunk(stored, out, where);
  } else {
    check_codec(c, where);
  }
}

}  // namespace hewmesh::io::detail
