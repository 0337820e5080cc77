// The noise-adaptive intensity filter before the CVT iteration (noise_filter.h): the strength rule, the
// filter's invariants, and that it raises accuracy on a noisy image without touching a clean one.
#include <catch2/catch.hpp>
#include <hewmesh/segment/cvt_input.h>
#include <hewmesh/segment/noise_filter.h>
#include <hewmesh/segment/segment.h>
#include <hewmesh/segment/segmentation_metrics.h>

#include <cmath>
#include <random>

#include "../segment_phantom.h"

using namespace hewmesh;

namespace {
double kept(double w) {
  const double v = (1 + 2 * w * w) / ((1 + 2 * w) * (1 + 2 * w));
  return v * v * v;
}
}  // namespace

TEST_CASE("noise filter strength: none at or below the target, just enough above it, capped", "[segment][noise_filter]") {
  segment::NoiseFilterParams p;
  p.target = 0.14;
  p.max_weight = 0.25;
  CHECK(segment::choose_noise_filter(0.10, 1.0, p).weight == 0.0);
  CHECK(segment::choose_noise_filter(0.14, 1.0, p).weight == 0.0);
  CHECK(segment::choose_noise_filter(0.0, 1.0, p).weight == 0.0);
  CHECK(segment::choose_noise_filter(0.3, 0.0, p).weight == 0.0);
  const auto c = segment::choose_noise_filter(0.029, 0.1, p);  // ρ = 0.29
  CHECK(c.noise_to_contrast == Approx(0.29));
  REQUIRE(c.weight > 0.0);
  REQUIRE(c.weight < p.max_weight);
  // The filtered noise is the target: σ² · kept(w) = (target · gap)².
  CHECK(std::sqrt(kept(c.weight)) * 0.29 == Approx(0.14).epsilon(1e-6));
  CHECK(segment::choose_noise_filter(0.035, 0.1, p).weight > c.weight);  // more noise, stronger
  CHECK(segment::choose_noise_filter(5.0, 1.0, p).weight == p.max_weight);
  // Just above the target the weight would be tiny: not applied.
  CHECK(segment::choose_noise_filter(0.145, 1.0, p).weight == 0.0);
  p.min_weight = 0;
  CHECK(segment::choose_noise_filter(0.145, 1.0, p).weight > 0.0);
}

TEST_CASE("noise filter keeps constants and the background, lowers white noise, and ignores the thread count",
          "[segment][noise_filter]") {
  const int n = 24;
  Volume v(Grid::axis_aligned({n, n, n}, {1, 1, 1}));
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) v.at(x, y, z) = x < 4 ? 0.0f : x < 8 ? 0.5f : static_cast<float>(0.7 + noise(rng));
  v.at(0, 0, 0) = -1.0f;  // lo: the minimum of the clustered voxels maps to f = 0
  segment::CvtInput a = segment::prepare_cvt_input(v, nullptr), b = a;
  const auto before = a.f;
  const double w = 0.15;
  segment::filter_intensities(a, w, 1);
  segment::filter_intensities(b, w, 3);
  CHECK(a.f == b.f);
  double s0 = 0, s1 = 0, m0 = 0, m1 = 0;
  int cnt = 0;
  for (int z = 1; z + 1 < n; ++z)
    for (int y = 1; y + 1 < n; ++y)
      for (int x = 0; x < n; ++x) {
        const auto i = static_cast<std::size_t>(x + n * (y + n * z));
        if (x == 0) CHECK(a.f[i] == before[i]);  // f = 0 (the minimum) is neither filtered nor used
        if (x >= 5 && x <= 6) CHECK(a.f[i] == Approx(before[i]).margin(1e-6));  // a constant stays
        if (x >= 10 && x + 1 < n) {
          m0 += before[i];
          m1 += a.f[i];
          s0 += double(before[i]) * before[i];
          s1 += double(a.f[i]) * a.f[i];
          ++cnt;
        }
      }
  const double var0 = s0 / cnt - (m0 / cnt) * (m0 / cnt), var1 = s1 / cnt - (m1 / cnt) * (m1 / cnt);
  CHECK(var1 / var0 == Approx(kept(w)).epsilon(0.1));
  segment::CvtInput c = segment::prepare_cvt_input(v, nullptr);
  segment::filter_intensities(c, 0.0, 2);
  CHECK(c.f == before);
}

TEST_CASE("the noise filter raises HEWCVT's accuracy on a noisy phantom and leaves a clean one as it was",
          "[segment][noise_filter]") {
  auto sa = [](const test::Phantom& ph, double target, segment::SegmentReport* rep = nullptr) {
    segment::SegmentParams p;
    p.threads = 2;
    p.noise_filter_target = target;
    auto r = segment::segment_volume(ph.image, nullptr, p);
    if (rep) *rep = r.report;
    return std::pair{segment::evaluate_segmentation(r.labels, ph.truth, nullptr, 4).sa, r.labels};
  };
  const auto noisy = test::make_phantom(40, 15.0);  // class step 30, σ 15: ρ ≈ 0.45
  segment::SegmentReport rep;
  const double with = sa(noisy, 0.14, &rep).first, without = sa(noisy, 0.0).first;
  INFO("with " << with << " without " << without << " rho " << rep.noise_to_contrast << " w " << rep.noise_filter_weight);
  CHECK(rep.noise_to_contrast > 0.35);
  CHECK(rep.noise_filter_weight > 0.1);
  CHECK(with > without + 0.5);
  const auto clean = test::make_phantom(32, 2.0);  // ρ ≈ 0.07
  segment::SegmentReport rc;
  const auto a = sa(clean, 0.14, &rc), b = sa(clean, 0.0);
  CHECK(rc.noise_filter_weight == 0.0);
  CHECK(a.second.data == b.second.data);
}
