// Small helpers for `hewmesh bench ...`: repeated timing and medians, the process's resident memory and
// the bytes a folder holds. Benchmarks print one JSON line.
#pragma once
#include <hewmesh/core/stopwatch.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace hewmesh::tool {

inline double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Wall-clock seconds of f(), for CPU paths (GPU paths use timestamp queries).
template <class F>
double time_seconds(F&& f) {
  const core::Stopwatch clock;
  f();
  return clock.seconds();
}

// A "VmHWM:"-style field of /proc/self/status in bytes (0 where there is none).
inline int64_t proc_status_bytes(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::size_t n = std::strlen(field);
  while (std::getline(in, line))
    if (line.compare(0, n, field) == 0) return std::stoll(line.substr(n)) * 1024;  // "VmHWM:   123 kB"
  return 0;
}

// The peak resident set size of this process (VmHWM), and the resident size now (VmRSS), in bytes.
inline int64_t peak_rss_bytes() { return proc_status_bytes("VmHWM:"); }
inline int64_t rss_bytes() { return proc_status_bytes("VmRSS:"); }

// Resets the peak (VmHWM) to the resident size now, so that the next peak_rss_bytes() is the peak since
// this call; false where the kernel does not allow it (the peak then stays the whole run's).
inline bool reset_peak_rss() {
  std::FILE* f = std::fopen("/proc/self/clear_refs", "w");
  if (!f) return false;
  const bool ok = std::fputs("5", f) >= 0;
  return std::fclose(f) == 0 && ok;
}

// The bytes of the regular files below `folder`.
inline int64_t folder_bytes(const std::filesystem::path& folder) {
  int64_t total = 0;
  std::error_code ec;
  for (const auto& e : std::filesystem::recursive_directory_iterator(folder, ec))
    if (e.is_regular_file(ec)) total += static_cast<int64_t>(e.file_size(ec));
  return total;
}

}  // namespace hewmesh::tool
