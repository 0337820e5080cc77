// libFuzzer target for the Zarr v2 / OME-Zarr reader: the .zarray and .zattrs JSON and the decoding of a
// chunk. The input is "<.zarray text>\0<.zattrs text>\0<chunk bytes>" (missing parts are empty); it is
// laid out as a store (<dir>/.zattrs, <dir>/0/.zarray, the chunk as array 0's first chunk) and read back
// through the array layer and read_volume. A hewmesh::Error is the expected answer to a bad store;
// anything else (crash, leak, sanitizer report, other exception) is a bug. Arrays whose chunk or whole
// volume would exceed a few MiB are parsed but not read, to keep each run small.
#include <hewmesh/error.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/io/zarr_store.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

fs::path scratch_store() {
  const char* dir = std::getenv("HEWMESH_FUZZ_TMP");
  std::string d = dir && *dir ? dir : (access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp");
  return fs::path(d) / ("hewmesh-fuzz-" + std::to_string(::getpid()) + ".zarr");
}

void put(const fs::path& p, std::string_view s) {
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(s.data(), static_cast<std::streamsize>(s.size()));
}

std::string_view next_part(std::string_view& in) {
  const std::size_t z = in.find('\0');
  std::string_view part = in.substr(0, z);
  in = z == std::string_view::npos ? std::string_view() : in.substr(z + 1);
  return part;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hewmesh;
  std::string_view in(reinterpret_cast<const char*>(data), size);
  const std::string_view zarray = next_part(in), zattrs = next_part(in), chunk = in;
  const fs::path store = scratch_store();
  std::error_code ec;
  fs::remove_all(store, ec);
  fs::create_directories(store / "0", ec);
  put(store / "0" / ".zarray", zarray);
  if (!zattrs.empty()) put(store / ".zattrs", zattrs);
  try {
    const io::ZarrArray a = io::ZarrArray::open(store, "0");
    const std::vector<int64_t> first(a.meta().shape.size(), 0);
    if (a.chunk_bytes() <= (std::size_t{4} << 20)) {
      const fs::path key = store / "0" / a.chunk_key(first);
      fs::create_directories(key.parent_path(), ec);
      put(key, chunk);
      std::vector<std::byte> buf(a.chunk_bytes());
      a.read_chunk(first, buf);
      int64_t elements = 1;
      for (int64_t s : a.meta().shape) elements = s > 0 && elements <= (int64_t{1} << 22) / s ? elements * s : (int64_t{1} << 23);
      if (elements <= (int64_t{1} << 22)) {
        io::ReadOptions opts;
        opts.allow_nonfinite = true;
        opts.volume_index = 0;
        Volume v = io::read_volume(zattrs.empty() ? store / "0" : store, opts);
        if (static_cast<int64_t>(v.data.size()) != v.grid.voxel_count()) __builtin_trap();
      }
    }
  } catch (const Error&) {
  }
  fs::remove_all(store, ec);
  return 0;
}
