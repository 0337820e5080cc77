#include "byte_writer.h"

#include <hewmesh/error.h>

#include <zlib.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

namespace hewmesh::io::detail {

namespace {

template <class T>
bool in_range(double v) {
  if constexpr (std::is_floating_point_v<T>) {
    return true;
  } else {
    return std::isfinite(v) && v == std::floor(v) && v >= static_cast<double>(std::numeric_limits<T>::min()) &&
           v <= static_cast<double>(std::numeric_limits<T>::max());
  }
}

template <class T>
bool all_in_range(const VoxelSource& s) {
  const int64_t n = s.count();
  for (int64_t i = 0; i < n; ++i)
    if (!in_range<T>(s.value(i))) return false;
  return true;
}

template <class T>
void store(const VoxelSource& s, int64_t begin, int64_t end, unsigned char* out) {
  for (int64_t i = begin; i < end; ++i) {
    T v = static_cast<T>(s.value(i));
    if constexpr (std::endian::native == std::endian::big && sizeof(T) > 1) {
      unsigned char b[sizeof(T)];
      std::memcpy(b, &v, sizeof(T));
      for (std::size_t k = 0; k < sizeof(T); ++k) out[k] = b[sizeof(T) - 1 - k];
    } else {
      std::memcpy(out, &v, sizeof(T));
    }
    out += sizeof(T);
  }
}

}  // namespace

bool fits_exactly(const VoxelSource& s, DataType t) {
  switch (t) {
    case DataType::UInt8: return all_in_range<uint8_t>(s);
    case DataType::Int8: return all_in_range<int8_t>(s);
    case DataType::UInt16: return all_in_range<uint16_t>(s);
    case DataType::Int16: return all_in_range<int16_t>(s);
    case DataType::UInt32: return all_in_range<uint32_t>(s);
    case DataType::Int32: return all_in_range<int32_t>(s);
    case DataType::Float32:
    case DataType::Float64: return true;
  }
  return false;
}

VoxelSource source_of(const Volume& v) {
  VoxelSource s;
  s.grid = &v.grid;
  s.f = v.data.data();
  s.type = fits_exactly(s, v.source_type) ? v.source_type : DataType::Float32;
  return s;
}

VoxelSource source_of(const TypedVolume& v) {
  VoxelSource s;
  s.grid = &v.grid;
  s.typed = &v;
  s.type = v.type;
  return s;
}

VoxelSource source_of(const LabelVolume& v) {
  VoxelSource s;
  s.grid = &v.grid;
  s.u = v.data.data();
  uint16_t mx = 0;
  for (uint16_t x : v.data) mx = std::max(mx, x);
  s.type = mx <= 255 ? DataType::UInt8 : DataType::UInt16;
  return s;
}

void encode_voxels(const VoxelSource& s, const ByteSink& sink) {
  HEWMESH_ASSERT(s.grid && (s.f || s.u || s.typed || s.count() == 0), "voxel source without data");
  const std::size_t vs = size_of(s.type);
  if (s.typed && s.type == s.typed->type && std::endian::native == std::endian::little) {  // the bytes as they are
    constexpr std::size_t kBytes = std::size_t{1} << 20;
    for (std::size_t b = 0; b < s.typed->bytes.size(); b += kBytes)
      sink(s.typed->bytes.data() + b, std::min(kBytes, s.typed->bytes.size() - b));
    return;
  }
  constexpr int64_t kChunk = 1 << 18;
  std::vector<unsigned char> buf(static_cast<std::size_t>(kChunk) * vs);
  const int64_t n = s.count();
  for (int64_t b = 0; b < n; b += kChunk) {
    int64_t e = std::min(n, b + kChunk);
    switch (s.type) {
      case DataType::UInt8: store<uint8_t>(s, b, e, buf.data()); break;
      case DataType::Int8: store<int8_t>(s, b, e, buf.data()); break;
      case DataType::UInt16: store<uint16_t>(s, b, e, buf.data()); break;
      case DataType::Int16: store<int16_t>(s, b, e, buf.data()); break;
      case DataType::UInt32: store<uint32_t>(s, b, e, buf.data()); break;
      case DataType::Int32: store<int32_t>(s, b, e, buf.data()); break;
      case DataType::Float32: store<float>(s, b, e, buf.data()); break;
      case DataType::Float64: store<double>(s, b, e, buf.data()); break;
    }
    sink(buf.data(), static_cast<std::size_t>(e - b) * vs);
  }
}

struct Deflater::State {
  z_stream z{};
  std::vector<unsigned char> out = std::vector<unsigned char>(1 << 18);
};

Deflater::Deflater(std::ostream& out, Framing framing) : out_(out), s_(std::make_unique<State>()) {
  int bits = framing == Framing::Gzip ? 15 + 16 : 15;
  if (deflateInit2(&s_->z, 6, Z_DEFLATED, bits, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    fail(ErrorKind::Internal, "zlib: deflateInit2 failed");
}

Deflater::~Deflater() { deflateEnd(&s_->z); }

void Deflater::pump(int flush) {
  z_stream& z = s_->z;
  for (;;) {
    z.next_out = s_->out.data();
    z.avail_out = static_cast<uInt>(s_->out.size());
    int rc = deflate(&z, flush);
    if (rc == Z_STREAM_ERROR) fail(ErrorKind::Internal, "zlib: deflate failed");
    std::size_t have = s_->out.size() - z.avail_out;
    out_.write(reinterpret_cast<const char*>(s_->out.data()), static_cast<std::streamsize>(have));
    written_ += have;
    if (flush == Z_FINISH ? rc == Z_STREAM_END : z.avail_out != 0) break;
  }
}

void Deflater::write(const void* data, std::size_t n) {
  z_stream& z = s_->z;
  const unsigned char* p = static_cast<const unsigned char*>(data);
  while (n > 0) {
    std::size_t k = std::min<std::size_t>(n, 1u << 30);
    z.next_in = const_cast<unsigned char*>(p);
    z.avail_in = static_cast<uInt>(k);
    pump(Z_NO_FLUSH);
    p += k;
    n -= k;
  }
}

void Deflater::finish() {
  if (finished_) return;
  s_->z.avail_in = 0;
  pump(Z_FINISH);
  finished_ = true;
}

uint64_t write_voxels(std::ostream& out, const VoxelSource& src, bool compress, Deflater::Framing framing) {
  if (!compress) {
    uint64_t n = 0;
    encode_voxels(src, [&](const void* p, std::size_t k) {
      out.write(static_cast<const char*>(p), static_cast<std::streamsize>(k));
      n += k;
    });
    return n;
  }
  Deflater d(out, framing);
  encode_voxels(src, [&](const void* p, std::size_t k) { d.write(p, k); });
  d.finish();
  return d.compressed_bytes();
}

}  // namespace hewmesh::io::detail
