// Small helpers for `hewmesh bench ...`: repeated timing and medians. Benchmarks print one JSON line.
#pragma once
#include <hewmesh/core/stopwatch.h>

#include <algorithm>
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

}  // namespace hewmesh::tool
