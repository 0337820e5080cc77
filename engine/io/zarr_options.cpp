#include <hewmesh/error.h>
#include <hewmesh/io/zarr_options.h>

#include <algorithm>
#include <string>

#include "text_header.h"

namespace hewmesh::io {

namespace {

struct CodecName {
  const char* name;
  ZarrCodec codec;
};
constexpr CodecName kCodecs[] = {{"none", ZarrCodec::None},           {"zlib", ZarrCodec::Zlib},
                                 {"gzip", ZarrCodec::Gzip},           {"zstd", ZarrCodec::Zstd},
                                 {"blosc-lz4", ZarrCodec::BloscLz4}, {"blosc-zstd", ZarrCodec::BloscZstd}};

}  // namespace

ZarrCodec parse_zarr_codec(std::string_view name) {
  const std::string l = detail::to_lower(detail::trim(name));
  for (const auto& c : kCodecs)
    if (l == c.name) return c.codec;
  fail(ErrorKind::InvalidInput, "--compressor '" + std::string(name) +
                                    "' is not a compressor; expected none, zlib, gzip, zstd, blosc-lz4 or blosc-zstd");
}

const char* to_string(ZarrCodec c) noexcept {
  for (const auto& e : kCodecs)
    if (e.codec == c) return e.name;
  return "?";
}

std::array<int64_t, 3> parse_chunks(std::string_view s) {
  std::array<int64_t, 3> d{};
  std::size_t start = 0;
  int n = 0;
  bool ok = true;
  for (; ok; ++n) {
    const std::size_t c = s.find(',', start);
    auto v = detail::parse_int(detail::trim(s.substr(start, c == std::string_view::npos ? std::string_view::npos : c - start)));
    ok = n < 3 && v && *v >= 1 && *v <= (int64_t{1} << 20);
    if (ok) d[static_cast<std::size_t>(n)] = *v;
    if (c == std::string_view::npos) break;
    start = c + 1;
  }
  if (!ok || n != 2) fail(ErrorKind::InvalidInput, "--chunks '" + std::string(s) + "': expected three integers >= 1, X,Y,Z voxels per chunk");
  return d;
}

int pyramid_level_count(const std::array<int64_t, 3>& dims, int pyramid_levels) {
  int levels = 1;
  std::array<int64_t, 3> d = dims;
  auto halve = [&] {
    for (auto& x : d) x = (x + 1) / 2;
  };
  const int64_t largest = *std::max_element(dims.begin(), dims.end());
  int max_levels = 1;
  for (int64_t x = largest; x > 1; x = (x + 1) / 2) ++max_levels;
  if (pyramid_levels > 0) return std::min(pyramid_levels, max_levels);
  while (*std::max_element(d.begin(), d.end()) >= 64) {
    halve();
    ++levels;
  }
  return levels;
}

}  // namespace hewmesh::io
