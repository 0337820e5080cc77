// hewmesh bench: benchmarks (not tests). Each prints one JSON line with medians over several runs.
//   bench reduce: GB/s of the GPU sum/min/max and histogram kernels (device time from timestamp
//   queries) and of their CPU references, on N random floats.
//   bench gho: cmd_bench_gho.cpp; bench segment: cmd_bench_segment.cpp.
#include <hewmesh/gpu/reduce_gpu.h>
#include <hewmesh/reduce/reduce.h>
#include <hewmesh/pipeline/device_policy.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <random>

#include "bench_util.h"
#include "commands.h"
#include "device.h"

namespace hewmesh::tool {

namespace {

struct ReduceBenchOptions {
  std::size_t size = 100'000'000;
  int runs = 7;
};

std::vector<float> random_floats(std::size_t n) {
  std::vector<float> v(n);
  std::mt19937 rng(12345);
  std::uniform_real_distribution<float> u(0.0f, 1000.0f);
  for (auto& x : v) x = u(rng);
  return v;
}

void bench_reduce(const GlobalOptions& g, const ReduceBenchOptions& o) {
  if (o.runs < 1) fail(ErrorKind::InvalidInput, "--runs must be at least 1");
  if (o.size < 1) fail(ErrorKind::InvalidInput, "--size must be at least 1");
  auto ctx = open_device(g);
  std::vector<float> data = random_floats(o.size);
  const double gb = double(o.size) * sizeof(float) / 1e9;
  nlohmann::json j;
  j["bench"] = "reduce";
  j["size"] = o.size;
  j["runs"] = o.runs;
  j["device"] = pipeline::device_label(ctx.get());

  std::vector<double> cpu_stats, cpu_hist;
  reduce::ReduceStats ref{};
  for (int r = 0; r < o.runs; ++r) cpu_stats.push_back(time_seconds([&] { ref = reduce::reduce_stats(data); }));
  for (int r = 0; r < o.runs; ++r) cpu_hist.push_back(time_seconds([&] { reduce::histogram256(data, 0.0f, 1000.0f); }));
  j["cpu_stats_seconds"] = median(cpu_stats);
  j["cpu_stats_gbps"] = gb / median(cpu_stats);
  j["cpu_histogram_seconds"] = median(cpu_hist);
  j["cpu_histogram_gbps"] = gb / median(cpu_hist);

  if (ctx) {
    gpu::Reducer reducer(*ctx);
    gpu::TypedBuffer<float> buf(*ctx, data.size());
    buf.upload(data);
    std::vector<double> gpu_stats, gpu_hist, gpu_stats_wall;
    reduce::ReduceStats got{};
    for (int r = 0; r < o.runs; ++r) {
      gpu::Timings t;
      gpu_stats_wall.push_back(time_seconds([&] { got = reducer.stats(buf, data.size(), &t); }));
      gpu_stats.push_back(t.total_seconds());
    }
    for (int r = 0; r < o.runs; ++r) {
      gpu::Timings t;
      reducer.histogram(buf, data.size(), 0.0f, 1000.0f, &t);
      gpu_hist.push_back(t.total_seconds());
    }
    j["gpu_stats_seconds"] = median(gpu_stats);
    j["gpu_stats_gbps"] = gb / median(gpu_stats);
    j["gpu_stats_wall_seconds"] = median(gpu_stats_wall);
    j["gpu_histogram_seconds"] = median(gpu_hist);
    j["gpu_histogram_gbps"] = gb / median(gpu_hist);
    j["gpu_vs_cpu_stats"] = median(cpu_stats) / median(gpu_stats);
    j["sum_relative_difference"] = std::abs(got.sum - ref.sum) / std::max(1.0, std::abs(ref.sum));
  }
  std::printf("%s\n", j.dump().c_str());
}

}  // namespace

void register_bench_gho(CLI::App& bench, GlobalOptions& g);      // cmd_bench_gho.cpp
void register_bench_segment(CLI::App& bench, GlobalOptions& g);  // cmd_bench_segment.cpp

void register_bench(CLI::App& app, GlobalOptions& g) {
  auto* bench = app.add_subcommand("bench", "Benchmarks (medians of several runs, one JSON line)");
  bench->require_subcommand(1);
  auto o = std::make_shared<ReduceBenchOptions>();
  auto* reduce = bench->add_subcommand("reduce", "Sum/min/max and 256-bin histogram: GPU kernels vs CPU reference");
  reduce->add_option("--size", o->size, "number of floats")->capture_default_str();
  reduce->add_option("--runs", o->runs, "runs per measurement (median is reported)")->capture_default_str();
  reduce->callback([&g, o] { bench_reduce(g, *o); });
  register_bench_gho(*bench, g);
  register_bench_segment(*bench, g);
}

}  // namespace hewmesh::tool
