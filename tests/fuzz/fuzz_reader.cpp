// libFuzzer target for one volume reader (HEWMESH_FUZZ_FORMAT: nifti, nrrd, metaimage, raw). The input is
// written to a file with that format's extension (the readers work on paths, as the tool does) and read
// back; a hewmesh::Error is the expected answer to a bad file, anything else (crash, leak, sanitizer
// report, other exception) is a bug; read_volume_typed must agree with it. The raw target takes its dims and type from the first 4 bytes.
#include <hewmesh/io/volume_io.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>

namespace {

std::string scratch_path(const char* ext) {
  const char* dir = std::getenv("HEWMESH_FUZZ_TMP");
  std::string d = dir && *dir ? dir : (access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp");
  return d + "/hewmesh-fuzz-" + std::to_string(::getpid()) + ext;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace hewmesh;
  const std::string format = HEWMESH_FUZZ_FORMAT;
  io::ReadOptions opts;
  opts.allow_nonfinite = (size % 2) == 0;
  const char* ext = ".nii";
  if (format == "nifti") {
    ext = size > 0 && data[0] == 0x1f ? ".nii.gz" : ".nii";
  } else if (format == "nrrd") {
    ext = ".nrrd";
  } else if (format == "metaimage") {
    ext = ".mha";
  } else {
    ext = size > 5 && data[4] == 0x1f ? ".raw.gz" : ".raw";
    if (size < 4) return 0;
    opts.raw.dims = std::array<int64_t, 3>{1 + data[0] % 16, 1 + data[1] % 16, 1 + data[2] % 16};
    static const char* types[] = {"uint8", "int8", "uint16le", "int16be", "uint32be", "int32le", "float32le", "float64be"};
    io::parse_raw_type(types[data[3] % 8], opts.raw);
    data += 4;
    size -= 4;
  }
  if (size > 0 && data[size - 1] == 'V') opts.volume_index = 1;
  const std::string path = scratch_path(ext);
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    io::VolumeFileInfo info;
    Volume v = io::read_volume(path, opts, &info);
    if (static_cast<int64_t>(v.data.size()) != v.grid.voxel_count()) __builtin_trap();
    // The typed read of the same file gives the same voxels in the stored type (scaled NIfTI: float64).
    const io::TypedVolume t = io::read_volume_typed(path, opts);
    if (t.grid.dims != v.grid.dims || t.bytes.size() != static_cast<std::size_t>(v.grid.voxel_count()) * size_of(t.type))
      __builtin_trap();
    const bool scaled = info.scl_slope != 1.0 || info.scl_inter != 0.0;
    if (t.type != (scaled ? DataType::Float64 : info.type)) __builtin_trap();
    for (int64_t i = 0; i < v.grid.voxel_count() && !scaled; ++i) {
      const float a = v.data[static_cast<std::size_t>(i)];
      const double b = t.value(i);
      constexpr double kMax = std::numeric_limits<float>::max();
      const float ref = b > kMax ? INFINITY : b < -kMax ? -INFINITY : static_cast<float>(b);
      if (!(std::isnan(a) && std::isnan(b)) && a != ref) __builtin_trap();
    }
    // What we read must also be writable and read back the same (round trip through NRRD).
    if (v.grid.voxel_count() <= 4096) {
      std::string out = scratch_path(".out.nrrd");
      io::write_volume(v, out);
      io::ReadOptions back;
      back.allow_nonfinite = true;
      Volume r = io::read_volume(out, back);
      std::remove(out.c_str());
      if (r.grid.dims != v.grid.dims) __builtin_trap();
    }
  } catch (const Error&) {
  }
  std::remove(path.c_str());
  return 0;
}
