// The engine's one thread helper (private to the engine; every folder may include "../core/parallel.h"):
// parallel loops on TBB. Exceptions thrown by a loop body reach the caller (the first one; the other
// chunks are cancelled).
//
// for_fixed_chunks / indices_where: [0, n) is cut into chunks of a fixed size (not one per thread), each
// chunk computes its own partial result, and the partials are merged in chunk order, so a result (sums,
// first examples, lists) is the same for any thread count.
// parallel_ranges: [0, n) cut into exactly `parts` contiguous ranges, for callers whose partial results
// are kept per part (the result then depends on the part count, not on scheduling).
#pragma once
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace hewmesh::core::detail {

// body(begin, end, partial) for each chunk in parallel, then merge(partial) for each chunk in order.
template <class Partial, class Body, class Merge>
void for_fixed_chunks(std::size_t n, std::size_t grain, Body&& body, Merge&& merge) {
  const std::size_t chunks = (n + grain - 1) / grain;
  std::vector<Partial> part(chunks);
  tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t k) { body(k * grain, std::min(n, (k + 1) * grain), part[k]); });
  for (auto& p : part) merge(p);
}

// f(i) for every i in [0, n) in parallel; for loops whose iterations write disjoint data.
template <class F>
void for_each_index(std::size_t n, F&& f, std::size_t grain = 4096) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) f(i);
  });
}

// The indices i in [0, n) with keep(i), in increasing order.
template <class Keep>
std::vector<std::size_t> indices_where(std::size_t n, Keep&& keep, std::size_t grain = 16384) {
  std::vector<std::size_t> out;
  for_fixed_chunks<std::vector<std::size_t>>(
      n, grain,
      [&](std::size_t b, std::size_t e, std::vector<std::size_t>& p) {
        for (std::size_t i = b; i < e; ++i)
          if (keep(i)) p.push_back(i);
      },
      [&](std::vector<std::size_t>& p) { out.insert(out.end(), p.begin(), p.end()); });
  return out;
}

// f() on at most `threads` threads (threads <= 0: as many as TBB may use). With for_fixed_chunks inside,
// the thread count changes the speed, never the result.
template <class F>
void with_threads(int threads, F&& f) {
  if (threads <= 0) {
    f();
    return;
  }
  tbb::task_arena arena(threads);
  arena.execute(f);
}

// threads > 0 as given; 0 or less: the threads TBB may use (the hardware's count unless a
// tbb::global_control limits it, as `hewmesh --threads N` does), at most 64.
inline int resolve_threads(int threads) {
  if (threads > 0) return threads;
  const std::size_t h = tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
  return static_cast<int>(std::clamp<std::size_t>(h, 1, 64));
}

// f(begin, end, part) for part = 0 .. parts−1, parts = clamp(threads, 1, n), the ranges
// [n·part/parts, n·(part+1)/parts), at most `threads` at a time.
template <class F>
void parallel_ranges(int64_t n, int threads, F&& f) {
  const int parts = static_cast<int>(std::max<int64_t>(1, std::min<int64_t>(threads, n)));
  if (parts == 1) {
    f(int64_t{0}, n, 0);
    return;
  }
  const auto bounds = [&](int p) { return n * p / parts; };
  tbb::task_arena arena(parts);
  arena.execute([&] { tbb::parallel_for(0, parts, 1, [&](int p) { f(bounds(p), bounds(p + 1), p); }); });
}

}  // namespace hewmesh::core::detail
