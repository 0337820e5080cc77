// The GPU segmentation equals the CPU reference on lavapipe (validation on, no message allowed): labels
// agree except for float ties (counted and bounded), with forced z-slab tiling, and on a volume larger
// than one 128 MiB binding (hidden tag [.large]: minutes on a shared 2-core machine; run it by hand).
#include <catch2/catch.hpp>
#include <hewmesh/gpu/segment_gpu.h>
#include <hewmesh/segment/segment.h>

#include <cmath>
#include <random>

#include "../engine/segment_phantom.h"
#include "gpu_test_context.h"

using namespace hewmesh;

namespace {
int64_t label_differences(const LabelVolume& a, const LabelVolume& b) {
  int64_t d = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) d += a.data[i] != b.data[i];
  return d;
}
// bias: the field selected by the data (the default, --bias auto) or off; forced: --bias on.
segment::SegmentParams params(segment::SegmentMethod m, bool bias, bool forced = false) {
  segment::SegmentParams p;
  p.method = m;
  p.bias = bias;
  p.bias_select = !forced;
  p.threads = 2;
  return p;
}
}  // namespace

TEST_CASE("GPU k-means, EWCVT and HEWCVT labels equal the CPU reference up to float ties", "[gpu][segment]") {
  HEWMESH_REQUIRE_GPU();
  auto ph = test::make_phantom(36, 10.0, 0.3);
  for (auto m : {segment::SegmentMethod::KMeans, segment::SegmentMethod::EWCVT, segment::SegmentMethod::HEWCVT})
    for (int mode : {0, 1, 2}) {  // off, on, auto; each with the volume-unbiased assignment (the default)
      const bool bias = mode != 0;
      segment::SegmentParams p = params(m, bias, mode == 1);
      // k-means with the bias field does not converge on this phantom (the field runs away); many refits
      // over chaotic iterations amplify float rounding between the devices, so this case keeps 10 refits.
      if (m == segment::SegmentMethod::KMeans && bias) p.bias_iterations = 10;
      segment::SegmentResult cpu = segment::segment_volume(ph.image, nullptr, p);
      segment::SegmentResult gpu = gpu::segment_volume_gpu(ctx, ph.image, nullptr, p);
      const int64_t diff = label_differences(cpu.labels, gpu.labels);
      INFO(to_string(m) << " bias mode " << mode << ": " << diff << " of " << cpu.labels.data.size()
                        << " labels differ; iterations " << cpu.report.iterations << " vs " << gpu.report.iterations);
      CHECK(double(diff) <= 1e-3 * double(cpu.labels.data.size()));
      CHECK(std::abs(gpu.report.final_energy - cpu.report.final_energy) <= 1e-3 * cpu.report.final_energy);
      CHECK(std::abs(gpu.report.iterations - cpu.report.iterations) <= 1);
      REQUIRE(gpu.report.centroids.size() == cpu.report.centroids.size());
      for (std::size_t k = 0; k < cpu.report.centroids.size(); ++k)
        CHECK(gpu.report.centroids[k] == Approx(cpu.report.centroids[k]).margin(0.05));
      CHECK_FALSE(gpu.report.kernel_seconds.empty());
      CHECK(gpu.report.bias_degree_history == cpu.report.bias_degree_history);
      CHECK(std::abs(gpu.report.volume_rounds - cpu.report.volume_rounds) <= 1);
    }
  test::require_no_validation_messages();
}

TEST_CASE("GPU segmentation with a mask keeps outside voxels 0 and matches the CPU", "[gpu][segment]") {
  HEWMESH_REQUIRE_GPU();
  auto ph = test::make_phantom(30, 6.0);
  LabelVolume mask(ph.image.grid, 0);
  for (std::size_t i = 0; i < mask.data.size(); ++i) mask.data[i] = ph.truth.data[i] != 0;
  segment::SegmentParams p = params(segment::SegmentMethod::HEWCVT, false);
  p.classes = 3;
  segment::SegmentResult cpu = segment::segment_volume(ph.image, &mask, p);
  segment::SegmentResult gpu = gpu::segment_volume_gpu(ctx, ph.image, &mask, p);
  for (std::size_t i = 0; i < mask.data.size(); ++i)
    if (!mask.data[i]) REQUIRE(gpu.labels.data[i] == 0);
  CHECK(double(label_differences(cpu.labels, gpu.labels)) <= 1e-3 * double(mask.data.size()));
  test::require_no_validation_messages();
}

TEST_CASE("z-slab tiling with omega halos gives the same labels as one binding", "[gpu][segment]") {
  HEWMESH_REQUIRE_GPU();
  auto ph = test::make_phantom(40, 10.0);
  segment::SegmentParams p = params(segment::SegmentMethod::HEWCVT, false);
  segment::SegmentResult whole = gpu::segment_volume_gpu(ctx, ph.image, nullptr, p);
  gpu::SegmentGpuOptions o;
  o.max_binding_bytes = 40 * 40 * 12 * 8;  // counts (8 bytes/voxel) in windows of 12 slices: 6-slice slabs + halos
  segment::SegmentResult tiled = gpu::segment_volume_gpu(ctx, ph.image, nullptr, p, o);
  CHECK(label_differences(whole.labels, tiled.labels) <= 40);
  CHECK(tiled.report.final_energy == Approx(whole.report.final_energy).epsilon(1e-4));
  test::require_no_validation_messages();
}

TEST_CASE("a 400x400x300 float volume, larger than a 128 MiB binding, segments on the GPU like on the CPU", "[gpu][segment][.large]") {
  HEWMESH_REQUIRE_GPU();
  Grid g = Grid::axis_aligned({400, 400, 300}, {1, 1, 1});
  Volume img(g);
  std::mt19937 rng(11);
  std::normal_distribution<float> noise(0.0f, 4.0f);
  for (int64_t z = 0; z < 300; ++z)
    for (int64_t y = 0; y < 400; ++y)
      for (int64_t x = 0; x < 400; ++x) {
        const int l = (x / 50 + y / 50 + z / 50) % 3;  // a checkerboard of 50³ blocks, 3 classes
        img.at(x, y, z) = 30.0f * float(l) + noise(rng);
      }
  INFO("max binding bytes " << ctx.max_binding_bytes());
  segment::SegmentParams p = params(segment::SegmentMethod::EWCVT, false);
  p.classes = 3;
  p.omega = 1;
  p.max_iterations = 3;
  p.merge = false;
  segment::SegmentResult cpu = segment::segment_volume(img, nullptr, p);
  segment::SegmentResult gpu = gpu::segment_volume_gpu(ctx, img, nullptr, p);
  CHECK(double(label_differences(cpu.labels, gpu.labels)) <= 1e-4 * double(img.data.size()));
  CHECK(gpu.report.iterations == cpu.report.iterations);
  test::require_no_validation_messages();
}

TEST_CASE("the GPU path's per-iteration snapshot equals its unmerged output at the last iteration", "[gpu][segment]") {
  HEWMESH_REQUIRE_GPU();
  auto ph = test::make_phantom(24, 8.0);
  segment::SegmentParams p = params(segment::SegmentMethod::HEWCVT, true);
  p.merge = false;
  p.pv_volumes = false;  // the volume-unbiased assignment moves labels after the last iteration
  LabelVolume last;
  int calls = 0;
  p.progress = [&](const segment::SegmentIteration& it) {
    REQUIRE(it.snapshot);
    last = it.snapshot();
    ++calls;
  };
  segment::SegmentResult r = gpu::segment_volume_gpu(ctx, ph.image, nullptr, p);
  CHECK(calls == r.report.iterations);
  CHECK(last.data == r.labels.data);
  test::require_no_validation_messages();
}
