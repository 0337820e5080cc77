// Zarr v2 arrays: chunk keys, whole-chunk reading and writing, region reading over the chunks a box
// touches, each chunk an independent task.
#include <hewmesh/error.h>
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/io/zarr_store.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sys/stat.h>

#include <tbb/enumerable_thread_specific.h>

#include "../core/parallel.h"
#include "zarr_codecs.h"

namespace hewmesh::io {

namespace fs = std::filesystem;

namespace {

template <class F>
void visit_type(DataType t, F&& f) {
  switch (t) {
    case DataType::UInt8: f.template operator()<uint8_t>(); break;
    case DataType::Int8: f.template operator()<int8_t>(); break;
    case DataType::UInt16: f.template operator()<uint16_t>(); break;
    case DataType::Int16: f.template operator()<int16_t>(); break;
    case DataType::UInt32: f.template operator()<uint32_t>(); break;
    case DataType::Int32: f.template operator()<int32_t>(); break;
    case DataType::Float32: f.template operator()<float>(); break;
    case DataType::Float64: f.template operator()<double>(); break;
  }
}

// The bytes of a file into out, or false if it does not exist. Other failures throw Io naming `where`.
bool read_file(const fs::path& file, detail::ChunkBuffer& out, const std::string& where) {
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (!f) {
    if (errno == ENOENT || errno == ENOTDIR) return false;
    fail(ErrorKind::Io, where + ": cannot read: " + std::strerror(errno));
  }
  struct stat st {};
  if (::fstat(::fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
    std::fclose(f);
    fail(ErrorKind::InvalidInput, where + ": not a regular file (a folder? wrong dimension_separator?)");
  }
  out.resize(static_cast<std::size_t>(st.st_size));
  const std::size_t n = out.size() ? std::fread(out.data(), 1, out.size(), f) : 0;
  const bool err = std::ferror(f) || n != out.size();
  std::fclose(f);
  if (err) fail(ErrorKind::Io, where + ": read error");
  return true;
}

void fill_with(DataType t, double value, std::span<std::byte> out) {
  visit_type(t, [&]<class T>() {
    T* p = reinterpret_cast<T*>(out.data());
    std::fill(p, p + out.size() / sizeof(T), static_cast<T>(value));
  });
}

void swap_bytes(std::span<std::byte> data, std::size_t item) {
  for (std::size_t i = 0; i + item <= data.size(); i += item) std::reverse(data.begin() + i, data.begin() + i + item);
}

// Row-major (C) strides in elements for a shape.
std::vector<int64_t> c_strides(const std::vector<int64_t>& shape) {
  std::vector<int64_t> s(shape.size(), 1);
  for (std::size_t a = shape.size(); a-- > 1;) s[a - 1] = s[a] * shape[a];
  return s;
}

// An F-order chunk rearranged into C order.
void fortran_to_c(std::span<std::byte> data, const std::vector<int64_t>& shape, std::size_t item) {
  std::vector<std::byte> f(data.begin(), data.end());
  const std::size_t n = shape.size();
  std::vector<int64_t> idx(n, 0), fstride(n, 1);
  for (std::size_t a = 1; a < n; ++a) fstride[a] = fstride[a - 1] * shape[a - 1];
  const std::size_t count = data.size() / item;
  for (std::size_t c = 0; c < count; ++c) {
    int64_t fi = 0;
    for (std::size_t a = 0; a < n; ++a) fi += idx[a] * fstride[a];
    std::memcpy(data.data() + c * item, f.data() + static_cast<std::size_t>(fi) * item, item);
    for (std::size_t a = n; a-- > 0;) {
      if (++idx[a] < shape[a]) break;
      idx[a] = 0;
    }
  }
}

std::vector<int64_t> unravel(int64_t linear, const std::vector<int64_t>& grid) {
  std::vector<int64_t> c(grid.size());
  for (std::size_t a = grid.size(); a-- > 0;) {
    c[a] = linear % grid[a];
    linear /= grid[a];
  }
  return c;
}

}  // namespace

void convert_elements(DataType from, const void* src, DataType to, void* dst, std::size_t n) {
  if (from == to) {
    std::memcpy(dst, src, n * size_of(from));
    return;
  }
  visit_type(from, [&]<class F>() {
    visit_type(to, [&]<class T>() {
      const F* a = static_cast<const F*>(src);
      T* b = static_cast<T*>(dst);
      for (std::size_t i = 0; i < n; ++i) b[i] = static_cast<T>(a[i]);
    });
  });
}

int64_t ZarrBox::elements() const {
  int64_t n = 1;
  for (std::size_t a = 0; a < begin.size(); ++a) n *= std::max<int64_t>(0, end[a] - begin[a]);
  return n;
}

ZarrArray ZarrArray::open(const fs::path& store, const std::string& array_path) {
  ZarrArray z;
  z.store_ = store;
  z.array_path_ = array_path;
  detail::ChunkBuffer text;
  const std::string where = z.where(".zarray");
  if (!read_file(z.folder() / ".zarray", text, where)) fail(ErrorKind::Io, where + ": missing (not a Zarr v2 array)");
  z.meta_ = parse_zarray(std::string_view(reinterpret_cast<const char*>(text.data()), text.size()), where);
  return z;
}

ZarrArray ZarrArray::create(const fs::path& store, const std::string& array_path, const ZarrArrayMeta& meta) {
  ZarrArray z;
  z.store_ = store;
  z.array_path_ = array_path;
  const std::string text = format_zarray(meta);
  z.meta_ = parse_zarray(text, z.where(".zarray"));  // the same checks as a reader's
  std::error_code ec;
  fs::create_directories(z.folder(), ec);
  if (!fs::is_directory(z.folder())) fail(ErrorKind::Io, z.where("") + ": cannot create folder: " + ec.message());
  write_atomic(z.folder() / ".zarray", [&](std::ostream& out) { out << text; });
  return z;
}

fs::path ZarrArray::folder() const { return array_path_.empty() ? store_ : store_ / array_path_; }

std::string ZarrArray::where(const std::string& key) const {
  std::string k = array_path_.empty() ? key : key.empty() ? array_path_ : array_path_ + "/" + key;
  return store_.string() + (k.empty() ? "" : ": " + k);
}

std::string ZarrArray::chunk_key(std::span<const int64_t> chunk) const {
  std::string key;
  for (std::size_t a = 0; a < chunk.size(); ++a) {
    if (a) key += meta_.dimension_separator;
    key += std::to_string(chunk[a]);
  }
  return key;
}

std::size_t ZarrArray::chunk_bytes() const { return static_cast<std::size_t>(meta_.chunk_elements()) * meta_.item_size(); }

ZarrBox ZarrArray::chunk_box(std::span<const int64_t> chunk) const {
  ZarrBox b;
  for (std::size_t a = 0; a < chunk.size(); ++a) {
    b.begin.push_back(chunk[a] * meta_.chunks[a]);
    b.end.push_back(std::min(meta_.shape[a], (chunk[a] + 1) * meta_.chunks[a]));
  }
  return b;
}

void ZarrArray::read_chunk(std::span<const int64_t> chunk, std::span<std::byte> out) const {
  detail::ChunkBuffer stored;
  read_chunk(chunk, out, stored);
}

void ZarrArray::read_chunk(std::span<const int64_t> chunk, std::span<std::byte> out, detail::ChunkBuffer& stored) const {
  HEWMESH_ASSERT(out.size() == chunk_bytes() && chunk.size() == meta_.shape.size(), "read_chunk: buffer or index size");
  const std::string key = chunk_key(chunk);
  if (!read_file(folder() / key, stored, where(key))) {
    fill_with(meta_.type, meta_.fill_value, out);
    return;
  }
  detail::decode_chunk(meta_.compressor, stored.view(), out, where(key));
  if (meta_.big_endian) swap_bytes(out, meta_.item_size());
  if (meta_.fortran_order && meta_.chunks.size() > 1) fortran_to_c(out, meta_.chunks, meta_.item_size());
}

void ZarrArray::write_chunk(std::span<const int64_t> chunk, std::span<const std::byte> data) const {
  detail::ChunkBuffer encoded;
  write_chunk(chunk, data, encoded);
}

void ZarrArray::write_chunk(std::span<const int64_t> chunk, std::span<const std::byte> data, detail::ChunkBuffer& encoded) const {
  HEWMESH_ASSERT(data.size() == chunk_bytes() && chunk.size() == meta_.shape.size(), "write_chunk: buffer or index size");
  HEWMESH_ASSERT(!meta_.big_endian && !meta_.fortran_order, "write_chunk: hewmesh writes little-endian C order only");
  const std::string key = chunk_key(chunk);
  const fs::path file = folder() / key;
  if (meta_.dimension_separator == '/') {
    std::error_code ec;
    fs::create_directories(file.parent_path(), ec);  // concurrent creators of one folder all succeed
    if (!fs::is_directory(file.parent_path())) fail(ErrorKind::Io, where(key) + ": cannot create folder: " + ec.message());
  }
  detail::encode_chunk(meta_.compressor, data, meta_.item_size(), encoded);
  write_atomic(file, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(encoded.data()), static_cast<std::streamsize>(encoded.size()));
  });
}

void ZarrArray::read_region(const ZarrBox& box, DataType out_type, void* out) const {
  const std::size_t n = meta_.shape.size();
  HEWMESH_ASSERT(box.begin.size() == n && box.end.size() == n, "read_region: box rank");
  for (std::size_t a = 0; a < n; ++a)
    HEWMESH_ASSERT(0 <= box.begin[a] && box.begin[a] <= box.end[a] && box.end[a] <= meta_.shape[a], "read_region: box outside the shape");
  if (box.elements() == 0) return;
  // The chunks the box touches: [first, last] per axis.
  std::vector<int64_t> first(n), count(n);
  for (std::size_t a = 0; a < n; ++a) {
    first[a] = box.begin[a] / meta_.chunks[a];
    count[a] = (box.end[a] - 1) / meta_.chunks[a] - first[a] + 1;
  }
  int64_t total = 1;
  for (int64_t c : count) total *= c;
  std::vector<int64_t> box_shape(n);
  for (std::size_t a = 0; a < n; ++a) box_shape[a] = box.end[a] - box.begin[a];
  const auto out_stride = c_strides(box_shape), chunk_stride = c_strides(meta_.chunks);
  const std::size_t out_item = size_of(out_type), in_item = meta_.item_size();
  struct Scratch {
    detail::ChunkBuffer decoded, stored;
  };
  tbb::enumerable_thread_specific<Scratch> scratch;  // one chunk's buffers per thread, reused
  core::detail::for_each_index(static_cast<std::size_t>(total), [&](std::size_t t) {
    std::vector<int64_t> chunk = unravel(static_cast<int64_t>(t), count);
    for (std::size_t a = 0; a < n; ++a) chunk[a] += first[a];
    Scratch& s = scratch.local();
    s.decoded.resize(chunk_bytes());
    const std::byte* data = s.decoded.data();
    read_chunk(chunk, s.decoded.span(), s.stored);
    // The part of the box inside this chunk, copied row by row (the last axis is contiguous in both).
    std::vector<int64_t> lo(n), hi(n);
    for (std::size_t a = 0; a < n; ++a) {
      lo[a] = std::max(box.begin[a], chunk[a] * meta_.chunks[a]);
      hi[a] = std::min(box.end[a], (chunk[a] + 1) * meta_.chunks[a]);
    }
    std::vector<int64_t> p = lo;
    const std::size_t row = static_cast<std::size_t>(hi[n - 1] - lo[n - 1]);
    for (;;) {
      int64_t src = 0, dst = 0;
      for (std::size_t a = 0; a < n; ++a) {
        src += (p[a] - chunk[a] * meta_.chunks[a]) * chunk_stride[a];
        dst += (p[a] - box.begin[a]) * out_stride[a];
      }
      convert_elements(meta_.type, data + static_cast<std::size_t>(src) * in_item, out_type,
                       static_cast<std::byte*>(out) + static_cast<std::size_t>(dst) * out_item, row);
      std::size_t a = n - 1;
      while (a-- > 0 && ++p[a] == hi[a]) p[a] = lo[a];
      if (a == static_cast<std::size_t>(-1)) break;
    }
  }, 1);
}

namespace {

// f(chunk, decoded, coded) for every chunk of `grid` in parallel, with two buffers per thread, reused.
template <class F>
void for_each_chunk(const std::vector<int64_t>& grid, F&& f) {
  int64_t total = 1;
  for (int64_t g : grid) total *= g;
  struct Scratch {
    detail::ChunkBuffer decoded, coded;
  };
  tbb::enumerable_thread_specific<Scratch> scratch;
  core::detail::for_each_index(static_cast<std::size_t>(total), [&](std::size_t t) {
    Scratch& s = scratch.local();
    f(unravel(static_cast<int64_t>(t), grid), s.decoded, s.coded);
  }, 1);
}

}  // namespace

void ZarrArray::write_all_chunks(const ChunkFill& fill) const {
  for_each_chunk(meta_.chunk_grid(), [&](const std::vector<int64_t>& chunk, detail::ChunkBuffer& decoded, detail::ChunkBuffer& encoded) {
    decoded.resize(chunk_bytes());
    std::memset(decoded.data(), 0, decoded.size());  // edge chunks: the padding beyond the shape
    fill(chunk, decoded.span());
    write_chunk(chunk, decoded.view(), encoded);
  });
}

void ZarrArray::read_all_chunks(const ChunkVisit& visit) const {
  for_each_chunk(meta_.chunk_grid(), [&](const std::vector<int64_t>& chunk, detail::ChunkBuffer& decoded, detail::ChunkBuffer& stored) {
    decoded.resize(chunk_bytes());
    read_chunk(chunk, decoded.span(), stored);
    visit(chunk, decoded.view());
  });
}

}  // namespace hewmesh::io
