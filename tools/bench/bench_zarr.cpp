// OME-Zarr write and read speed per compressor on an N³ uint8 volume (default 512³): a brain-like
// phantom (four nested ellipsoidal tissues, a smooth non-uniformity, uniform noise of ±2 grey levels in
// the background and ±6 in the tissues), written with write_ome_zarr_image (one level, 64³ chunks unless
// --chunks) and read back whole with read_volume; then its tissue labels (0..4) the same way with
// write_ome_zarr_labels and read_labels.
// Prints one line per compressor: wall seconds, process CPU seconds (all threads) and MB/s of raw voxel
// bytes (N³ bytes, per wall second) for writing and reading (medians of --runs); "chunks" is the same
// store read with ZarrArray::read_region into a buffer of the stored type allocated beforehand (decoding
// and assembly only, no float volume); then stored bytes and the compression ratio, and all of it as one
// JSON line.
// Reading follows writing, so the chunk files are in the page cache: this measures decoding and
// assembly, not the disk.
// Usage: bench_zarr [--size N] [--runs R] [--chunks C] [--dir DIR]
#include <hewmesh/io/ome_zarr.h>
#include <hewmesh/io/volume_io.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <ctime>
#include <functional>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace hewmesh;

namespace {

// The phantom's image and its tissue labels.
Volume phantom(int64_t n, LabelVolume& labels) {
  Volume v(Grid::axis_aligned({n, n, n}, {1, 1, 1}));
  v.source_type = DataType::UInt8;
  labels = LabelVolume(v.grid);
  const double c = 0.5 * static_cast<double>(n - 1);
  for (int64_t z = 0; z < n; ++z)
    for (int64_t y = 0; y < n; ++y)
      for (int64_t x = 0; x < n; ++x) {
        const double dx = (x - c) / (0.42 * n), dy = (y - c) / (0.48 * n), dz = (z - c) / (0.40 * n);
        const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
        const int label = r > 1.0 ? 0 : r > 0.92 ? 1 : r > 0.75 ? 2 : r > 0.35 ? 3 : 4;
        static const double grey[] = {10, 60, 110, 160, 110};
        const double tissue = grey[label];
        labels.at(x, y, z) = static_cast<uint16_t>(label);
        const double bias = 1.0 + 0.1 * std::sin(3.0 * x / n) * std::cos(2.0 * z / n);
        const uint32_t h = static_cast<uint32_t>((x * 73856093) ^ (y * 19349663) ^ (z * 83492791)) * 2654435761u;
        const double noise = (static_cast<double>(h >> 24) / 255.0 - 0.5) * (label == 0 ? 4.0 : 12.0);
        v.at(x, y, z) = static_cast<float>(std::clamp(std::round(tissue * bias + noise), 0.0, 255.0));
      }
  return v;
}

double cpu_now() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Wall seconds of f(); its process CPU seconds (all threads) added to *cpu.
double seconds_of(const std::function<void()>& f, std::vector<double>& cpu) {
  const double c0 = cpu_now();
  const auto t0 = std::chrono::steady_clock::now();
  f();
  cpu.push_back(cpu_now() - c0);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

uint64_t folder_bytes(const fs::path& dir) {
  uint64_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) n += e.file_size();
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  int64_t size = 512, chunk = 64;
  int runs = 3;
  fs::path dir = fs::temp_directory_path();
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--size") size = std::atoll(argv[i + 1]);
    else if (a == "--runs") runs = std::atoi(argv[i + 1]);
    else if (a == "--chunks") chunk = std::atoll(argv[i + 1]);
    else if (a == "--dir") dir = argv[i + 1];
    else {
      std::fprintf(stderr, "usage: bench_zarr [--size N] [--runs R] [--chunks C] [--dir DIR]\n");
      return 2;
    }
  }
  LabelVolume labels;
  const Volume v = phantom(size, labels);
  const double mb = static_cast<double>(v.grid.voxel_count()) / 1e6;
  const fs::path store = dir / ("bench_zarr_" + std::to_string(::getpid()) + ".zarr");
  nlohmann::json j = {{"bench", "zarr"}, {"size", size}, {"chunks", chunk}, {"runs", runs}, {"raw_mb", mb}};
  for (const char* what : {"image", "labels"}) {
    std::printf("%-6s %-11s %8s %8s %10s %8s %8s %10s %8s %8s %10s %12s %7s\n", what, "compressor", "write s", "cpu s", "write MB/s",
                "read s", "cpu s", "read MB/s", "chunks s", "cpu s", "chunk MB/s", "stored bytes", "ratio");
    for (io::ZarrCodec c : {io::ZarrCodec::None, io::ZarrCodec::Zlib, io::ZarrCodec::Gzip, io::ZarrCodec::Zstd,
                            io::ZarrCodec::BloscLz4, io::ZarrCodec::BloscZstd}) {
      io::ZarrWriteOptions o;
      o.chunks = {chunk, chunk, chunk};
      o.compressor = c;
      o.pyramid_levels = 1;
      const bool image = std::strcmp(what, "image") == 0;
      std::vector<double> w, r, wc, rc, cr, crc;
      std::vector<uint8_t> native(static_cast<std::size_t>(v.grid.voxel_count()), 1);
      uint64_t stored = 0;
      for (int k = 0; k < runs; ++k) {
        w.push_back(seconds_of([&] { image ? io::write_ome_zarr_image(v, store, o) : io::write_ome_zarr_labels(labels, store, o); }, wc));
        stored = folder_bytes(store);
        bool same = false;  // every voxel for read_volume/read_labels, the two ends for the chunk read
        r.push_back(seconds_of([&] { same = image ? io::read_volume(store).data == v.data : io::read_labels(store).data == labels.data; }, rc));
        cr.push_back(seconds_of([&] {
          const io::OmeImage img = io::open_ome_zarr(store, image ? "" : "labels/segmentation");
          const auto& shape = img.arrays[0].meta().shape;
          img.arrays[0].read_region({{0, 0, 0}, shape}, DataType::UInt8, native.data());
        }, crc));
        same = same && native.front() == (image ? v.data.front() : labels.data.front()) &&
               native.back() == (image ? v.data.back() : labels.data.back());
        if (!same) {
          std::fprintf(stderr, "bench_zarr: %s %s: read-back differs\n", what, io::to_string(c));
          return 1;
        }
      }
      fs::remove_all(store);
      const double ws = median(w), rs = median(r), wcs = median(wc), rcs = median(rc), ks = median(cr), kcs = median(crc);
      std::printf("%-6s %-11s %8.2f %8.2f %10.0f %8.2f %8.2f %10.0f %8.2f %8.2f %10.0f %12llu %7.2f\n", what, io::to_string(c), ws,
                  wcs, mb / ws, rs, rcs, mb / rs, ks, kcs, mb / ks,
                  static_cast<unsigned long long>(stored), static_cast<double>(v.grid.voxel_count()) / static_cast<double>(stored));
      j[what][io::to_string(c)] = {{"write_seconds", ws}, {"write_cpu_seconds", wcs}, {"write_mbps", mb / ws},
                                   {"read_seconds", rs},  {"read_cpu_seconds", rcs},  {"read_mbps", mb / rs},
                                   {"chunk_read_seconds", ks}, {"chunk_read_cpu_seconds", kcs}, {"chunk_read_mbps", mb / ks},
                                   {"stored_bytes", stored}};
    }
  }
  std::printf("%s\n", j.dump().c_str());
  return 0;
}
