#include "byte_reader.h"

#include <fmt/format.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cerrno>
#include <cstring>
#include <limits>
#include <sys/stat.h>
#include <type_traits>

namespace hewmesh::io::detail {

namespace {
constexpr std::size_t kChunk = 1 << 20;
}

void ByteReader::read_exact(void* buffer, std::size_t n, const std::string& what) {
  std::size_t got = read(buffer, n);
  if (got != n)
    fail(ErrorKind::InvalidInput, name() + ": truncated: " + what + " needs " + std::to_string(n) + " bytes, got " +
                                      std::to_string(got));
}

void ByteReader::skip(uint64_t n, const std::string& what) {
  char tmp[4096];
  uint64_t done = 0;
  while (done < n) {
    std::size_t want = static_cast<std::size_t>(std::min<uint64_t>(sizeof tmp, n - done));
    std::size_t got = read(tmp, want);
    done += got;
    if (got < want)
      fail(ErrorKind::InvalidInput, name() + ": truncated: " + what + " needs " + std::to_string(n) +
                                        " bytes, got " + std::to_string(done));
  }
}

bool ByteReader::at_end() {
  char c;
  return read(&c, 1) == 0;
}

// ---------------------------------------------------------------------------------------------------------

FileReader::FileReader(const std::filesystem::path& file, std::string display)
    : name_(display.empty() ? file.string() : std::move(display)), buf_(kChunk) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) {
    int err = errno;
    if (err == ENOENT) fail(ErrorKind::Io, name_ + ": no such file");
    fail(ErrorKind::Io, name_ + ": cannot open: " + std::strerror(err));
  }
  if (S_ISDIR(st.st_mode)) fail(ErrorKind::Io, name_ + ": is a directory, expected a volume file");
  if (!S_ISREG(st.st_mode)) fail(ErrorKind::Io, name_ + ": not a regular file, expected a volume file");
  f_ = std::fopen(file.c_str(), "rb");
  if (!f_) {
    int err = errno;
    fail(ErrorKind::Io, name_ + ": cannot read: " + std::strerror(err));
  }
  size_ = static_cast<uint64_t>(st.st_size);
  if (size_ == 0) {
    std::fclose(f_);
    f_ = nullptr;
    fail(ErrorKind::InvalidInput, name_ + ": empty file, expected a volume");
  }
}

FileReader::~FileReader() {
  if (f_) std::fclose(f_);
}

void FileReader::fill() {
  if (pos_ < end_) return;
  pos_ = 0;
  end_ = std::fread(buf_.data(), 1, buf_.size(), f_);
  if (end_ == 0 && std::ferror(f_)) {
    int err = errno;
    fail(ErrorKind::Io, name_ + ": read error: " + std::strerror(err));
  }
}

std::size_t FileReader::read(void* buffer, std::size_t n) {
  char* out = static_cast<char*>(buffer);
  std::size_t done = 0;
  while (done < n) {
    if (pos_ == end_) {
      // Large reads bypass the buffer.
      if (n - done >= buf_.size()) {
        std::size_t got = std::fread(out + done, 1, n - done, f_);
        if (got == 0 && std::ferror(f_)) {
          int err = errno;
          fail(ErrorKind::Io, name_ + ": read error: " + std::strerror(err));
        }
        done += got;
        consumed_ += got;
        if (got == 0) break;
        continue;
      }
      fill();
      if (end_ == 0) break;
    }
    std::size_t k = std::min(n - done, end_ - pos_);
    std::memcpy(out + done, buf_.data() + pos_, k);
    pos_ += k;
    done += k;
    consumed_ += k;
  }
  return done;
}

void FileReader::seek(uint64_t pos) {
  if (pos > size_) fail(ErrorKind::InvalidInput, name_ + ": truncated: offset " + std::to_string(pos) +
                                                      " is past the end of the file (" + std::to_string(size_) +
                                                      " bytes)");
  if (std::fseek(f_, static_cast<long>(pos), SEEK_SET) != 0)
    fail(ErrorKind::Io, name_ + ": cannot seek: " + std::strerror(errno));
  pos_ = end_ = 0;
  consumed_ = pos;
}

bool FileReader::getline(std::string& line, std::size_t max_len) {
  line.clear();
  bool any = false;
  for (;;) {
    fill();
    if (end_ == 0) return any;
    any = true;
    const char* start = buf_.data() + pos_;
    const char* nl = static_cast<const char*>(std::memchr(start, '\n', end_ - pos_));
    std::size_t k = nl ? static_cast<std::size_t>(nl - start) : end_ - pos_;
    if (line.size() + k > max_len)
      fail(ErrorKind::InvalidInput, name_ + ": header line longer than " + std::to_string(max_len) +
                                        " characters; is this a text header?");
    line.append(start, k);
    pos_ += k + (nl ? 1 : 0);
    consumed_ += k + (nl ? 1 : 0);
    if (nl) break;
  }
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

std::string FileReader::peek(std::size_t n) {
  fill();
  return std::string(buf_.data() + pos_, std::min(n, end_ - pos_));
}

// ---------------------------------------------------------------------------------------------------------

struct GzipReader::State {
  z_stream z{};
  std::vector<unsigned char> in;
  bool ended = false;   // a member ended and no further member follows
  bool started = false;
};

GzipReader::GzipReader(ByteReader& in) : in_(in), s_(std::make_unique<State>()) {
  s_->in.resize(kChunk);
  if (inflateInit2(&s_->z, 15 + 32) != Z_OK) fail(ErrorKind::Internal, "zlib: inflateInit2 failed");
}

GzipReader::~GzipReader() { inflateEnd(&s_->z); }

std::size_t GzipReader::read(void* buffer, std::size_t n) {
  State& s = *s_;
  z_stream& z = s.z;
  std::size_t done = 0;
  while (done < n && !s.ended) {
    if (z.avail_in == 0) {
      std::size_t got = in_.read(s.in.data(), s.in.size());
      if (got == 0) {
        if (!s.started)
          fail(ErrorKind::InvalidInput, name() + ": corrupt gzip stream: no compressed data");
        fail(ErrorKind::InvalidInput, name() + ": corrupt gzip stream: unexpected end of compressed data (truncated file?)");
      }
      z.next_in = s.in.data();
      z.avail_in = static_cast<uInt>(got);
    }
    s.started = true;
    std::size_t want = std::min<std::size_t>(n - done, std::numeric_limits<uInt>::max());
    z.next_out = static_cast<unsigned char*>(buffer) + done;
    z.avail_out = static_cast<uInt>(want);
    int rc = inflate(&z, Z_NO_FLUSH);
    done += want - z.avail_out;
    if (rc == Z_STREAM_END) {
      // Another gzip member may follow (gzip -c a b > ab.gz); anything else after the end is refused.
      if (z.avail_in == 0) {
        std::size_t got = in_.read(s.in.data(), s.in.size());
        z.next_in = s.in.data();
        z.avail_in = static_cast<uInt>(got);
      }
      if (z.avail_in == 0) {
        s.ended = true;
      } else if (z.avail_in >= 2 && z.next_in[0] == 0x1f && z.next_in[1] == 0x8b) {
        inflateReset(&z);
      } else {
        fail(ErrorKind::InvalidInput, name() + ": corrupt gzip stream: unexpected bytes after the end of the stream");
      }
    } else if (rc == Z_BUF_ERROR) {
      if (z.avail_out != 0 && z.avail_in != 0)
        fail(ErrorKind::InvalidInput, name() + ": corrupt gzip stream");
    } else if (rc != Z_OK) {
      std::string msg = z.msg ? z.msg : "error " + std::to_string(rc);
      if (rc == Z_MEM_ERROR) fail(ErrorKind::Io, name() + ": out of memory while inflating");
      fail(ErrorKind::InvalidInput, name() + ": corrupt gzip stream (" + msg + ")");
    }
  }
  return done;
}

bool is_gzip_magic(const std::string& b) {
  return b.size() >= 2 && static_cast<unsigned char>(b[0]) == 0x1f && static_cast<unsigned char>(b[1]) == 0x8b;
}

uint64_t max_inflated_size(uint64_t compressed) {
  if (compressed > std::numeric_limits<uint64_t>::max() / 1040) return std::numeric_limits<uint64_t>::max();
  return compressed * 1032 + 4096;
}

void check_dims(const std::string& file, const std::array<int64_t, 3>& dims, const char* source) {
  for (int64_t d : dims)
    if (d < 1)
      fail(ErrorKind::InvalidInput, file + ": invalid dims " + std::to_string(dims[0]) + "," + std::to_string(dims[1]) +
                                        "," + std::to_string(dims[2]) + " in " + source +
                                        "; expected every dimension >= 1");
}

uint64_t checked_byte_count(const std::string& file, const std::array<int64_t, 3>& dims, int64_t volumes,
                            DataType type) {
  uint64_t total = size_of(type);
  bool overflow = false;
  for (int64_t d : {dims[0], dims[1], dims[2], volumes})
    overflow |= d < 1 || __builtin_mul_overflow(total, static_cast<uint64_t>(d), &total);
  // Voxel indices are int64_t and the float copy needs 4 bytes a voxel: keep within 2^62 bytes.
  if (overflow || total > (uint64_t{1} << 62))
    fail(ErrorKind::InvalidInput, fmt::format("{}: dims {}{} of {} overflow a 64-bit byte count; expected a realistic size",
                                              file, dims_string(dims), volumes > 1 ? fmt::format("x{}", volumes) : "",
                                              to_string(type)));
  return total;
}

void drain(ByteReader& in) {
  char tmp[65536];
  while (in.read(tmp, sizeof tmp) == sizeof tmp) {
  }
}

std::string dims_string(const std::array<int64_t, 3>& d) {
  return std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]);
}

namespace {

// double -> float without undefined behaviour: out-of-range values become ±inf, NaN stays NaN.
inline float to_float(double v) {
  constexpr double m = std::numeric_limits<float>::max();
  if (v > m) return std::numeric_limits<float>::infinity();
  if (v < -m) return -std::numeric_limits<float>::infinity();
  return static_cast<float>(v);
}

template <class T>
void convert(const unsigned char* src, std::size_t n, bool swap, float* out) {
  for (std::size_t i = 0; i < n; ++i) {
    T v;
    std::memcpy(&v, src + i * sizeof(T), sizeof(T));
    if constexpr (sizeof(T) > 1) {
      if (swap) {
        if constexpr (sizeof(T) == 2) {
          uint16_t u;
          std::memcpy(&u, &v, 2);
          u = __builtin_bswap16(u);
          std::memcpy(&v, &u, 2);
        } else if constexpr (sizeof(T) == 4) {
          uint32_t u;
          std::memcpy(&u, &v, 4);
          u = __builtin_bswap32(u);
          std::memcpy(&v, &u, 4);
        } else {
          uint64_t u;
          std::memcpy(&u, &v, 8);
          u = __builtin_bswap64(u);
          std::memcpy(&v, &u, 8);
        }
      }
    }
    if constexpr (std::is_same_v<T, double>)
      out[i] = to_float(v);
    else
      out[i] = static_cast<float>(v);
  }
}

void convert_any(DataType t, const unsigned char* src, std::size_t n, bool swap, float* out) {
  switch (t) {
    case DataType::UInt8: return convert<uint8_t>(src, n, swap, out);
    case DataType::Int8: return convert<int8_t>(src, n, swap, out);
    case DataType::UInt16: return convert<uint16_t>(src, n, swap, out);
    case DataType::Int16: return convert<int16_t>(src, n, swap, out);
    case DataType::UInt32: return convert<uint32_t>(src, n, swap, out);
    case DataType::Int32: return convert<int32_t>(src, n, swap, out);
    case DataType::Float32: return convert<float>(src, n, swap, out);
    case DataType::Float64: return convert<double>(src, n, swap, out);
  }
}

}  // namespace

namespace {

void swap_bytes(unsigned char* p, std::size_t n, std::size_t size) {
  for (std::size_t i = 0; i < n; ++i, p += size) std::reverse(p, p + size);
}

}  // namespace

void decode_voxels(ByteReader& in, const VoxelEncoding& enc, int64_t count, VoxelSink& out, const std::string& what) {
  const std::size_t vsize = size_of(enc.type);
  const bool swap = enc.big_endian != (std::endian::native == std::endian::big);
  const std::size_t per_chunk = kChunk / vsize;
  std::vector<unsigned char> buf(out.typed ? 0 : per_chunk * vsize);
  const bool scale = enc.slope != 1.0 || enc.inter != 0.0;
  const uint64_t needed = static_cast<uint64_t>(count) * vsize;
  int64_t done = 0;
  while (done < count) {
    const std::size_t n = static_cast<std::size_t>(std::min<int64_t>(static_cast<int64_t>(per_chunk), count - done));
    unsigned char* dst = nullptr;
    if (out.typed) {
      out.raw.resize(out.raw.size() + n * vsize);
      dst = out.raw.data() + out.raw.size() - n * vsize;
    } else {
      dst = buf.data();
    }
    const std::size_t got = in.read(dst, n * vsize);
    if (got != n * vsize) {
      if (out.typed) out.raw.resize(out.raw.size() - n * vsize + got);
      fail(ErrorKind::InvalidInput, in.name() + ": truncated: " + what + " needs " + std::to_string(needed) +
                                        " bytes of voxel data, got " +
                                        std::to_string(static_cast<uint64_t>(done) * vsize + got));
    }
    if (out.typed) {
      if (swap && vsize > 1) swap_bytes(dst, n, vsize);
    } else {
      out.f.resize(out.f.size() + n);
      float* o = out.f.data() + out.f.size() - n;
      convert_any(enc.type, buf.data(), n, swap, o);
      if (scale)
        for (std::size_t i = 0; i < n; ++i) o[i] = to_float(o[i] * enc.slope + enc.inter);
    }
    done += static_cast<int64_t>(n);
  }
}

void append_value(VoxelSink& out, double v, DataType type, const std::string& file) {
  if (!out.typed) {
    out.f.push_back(to_float(v));
    return;
  }
  auto put = [&](auto x) {
    using T = decltype(x);
    if constexpr (std::is_integral_v<T>) {
      if (!(v == std::floor(v) && v >= static_cast<double>(std::numeric_limits<T>::min()) &&
            v <= static_cast<double>(std::numeric_limits<T>::max())))
        fail(ErrorKind::InvalidInput, file + ": value " + fmt::format("{}", v) + " does not fit the voxel type " + to_string(type));
    }
    if constexpr (std::is_same_v<T, float>) x = to_float(v);
    else x = static_cast<T>(v);
    const auto* p = reinterpret_cast<const unsigned char*>(&x);
    out.raw.insert(out.raw.end(), p, p + sizeof x);
  };
  switch (type) {
    case DataType::UInt8: return put(uint8_t{});
    case DataType::Int8: return put(int8_t{});
    case DataType::UInt16: return put(uint16_t{});
    case DataType::Int16: return put(int16_t{});
    case DataType::UInt32: return put(uint32_t{});
    case DataType::Int32: return put(int32_t{});
    case DataType::Float32: return put(float{});
    case DataType::Float64: return put(double{});
  }
}

void expect_end(ByteReader& in, uint64_t expected_bytes, const std::string& what) {
  char tmp[65536];
  uint64_t extra = 0;
  for (;;) {
    std::size_t got = in.read(tmp, sizeof tmp);
    if (got == 0) break;
    extra += got;
  }
  if (extra > 0)
    fail(ErrorKind::InvalidInput, in.name() + ": data size does not match the header: " + what + " needs " +
                                      std::to_string(expected_bytes) + " bytes, the file has " +
                                      std::to_string(extra) + " more");
}

}  // namespace hewmesh::io::detail
