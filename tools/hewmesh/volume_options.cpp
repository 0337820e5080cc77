#include "volume_options.h"

#include <hewmesh/error.h>

#include <cctype>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hewmesh::tool {

namespace {

// Engine parse errors become CLI11 validation errors so that they print like every other bad option.
template <class F>
void parse_or_throw(F f) {
  try {
    f();
  } catch (const hewmesh::Error& e) {
    throw CLI::ValidationError(e.what());
  }
}

}  // namespace

void add_read_options(CLI::App* cmd, io::ReadOptions& o) {
  cmd->add_option_function<std::string>(
         "--dims", [&o](const std::string& s) { parse_or_throw([&] { o.raw.dims = io::parse_dims(s); }); },
         "headerless raw input: voxels per axis, NX,NY,NZ (x fastest)")
      ->type_name("NX,NY,NZ");
  cmd->add_option_function<std::string>(
         "--type", [&o](const std::string& s) { parse_or_throw([&] { io::parse_raw_type(s, o.raw); }); },
         "headerless raw input: voxel type, uint8, int8, uint16le/be, int16le/be, uint32le/be, int32le/be, "
         "float32le/be, float64le/be (.rawb defaults to uint8)")
      ->type_name("TYPE");
  cmd->add_option_function<std::string>(
         "--spacing", [&o](const std::string& s) { parse_or_throw([&] { o.raw.spacing = io::parse_spacing(s); }); },
         "headerless raw input: voxel size in mm, SX,SY,SZ (default 1,1,1)")
      ->type_name("SX,SY,SZ");
  cmd->add_option_function<int>(
         "--volume", [&o](int k) { o.volume_index = k; }, "4D input: which volume to read (0-based)")
      ->type_name("K");
}

void add_write_options(CLI::App* cmd, io::WriteOptions& o) {
  cmd->add_option_function<std::string>(
         "--chunks", [&o](const std::string& s) { parse_or_throw([&] { o.zarr.chunks = io::parse_chunks(s); }); },
         ".zarr output: voxels per chunk, X,Y,Z (default 64,64,64)")
      ->type_name("X,Y,Z");
  cmd->add_option_function<std::string>(
         "--compressor", [&o](const std::string& s) { parse_or_throw([&] { o.zarr.compressor = io::parse_zarr_codec(s); }); },
         ".zarr output: none, zlib, gzip, zstd, blosc-lz4 (default, as python3-zarr) or blosc-zstd")
      ->type_name("NAME");
  cmd->add_option("--pyramid-levels", o.zarr.pyramid_levels,
                  ".zarr output: resolution levels including the full one (default 0: halve until every side < 64)")
      ->check(CLI::NonNegativeNumber)
      ->type_name("N");
}

// --memory-limit SIZE: bytes, or a number with K, M, G or T (powers of 1024; a trailing B or iB allowed).
uint64_t parse_memory_size(const std::string& text) {
  std::size_t end = 0;
  double v = 0;
  try {
    v = std::stod(text, &end);
  } catch (const std::exception&) {
    end = 0;
  }
  std::string unit = text.substr(end);
  for (char& c : unit) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (unit.size() > 1 && unit.back() == 'B') unit.pop_back();
  if (unit.size() > 1 && unit.back() == 'I') unit.pop_back();
  const std::string units = "KMGT";
  const std::size_t u = unit.empty() || unit == "B" ? std::string::npos : units.find(unit);
  if (end == 0 || !(v > 0) || !std::isfinite(v) || (!unit.empty() && unit != "B" && (unit.size() != 1 || u == std::string::npos)))
    fail(ErrorKind::InvalidInput, "--memory-limit " + text + ": expected a size such as 6G, 512M or 1000000000");
  const double bytes = v * (u == std::string::npos ? 1.0 : std::pow(1024.0, static_cast<double>(u + 1)));
  if (bytes >= 1.8e19) fail(ErrorKind::InvalidInput, "--memory-limit " + text + ": too large");
  return static_cast<uint64_t>(bytes);
}

}  // namespace hewmesh::tool
