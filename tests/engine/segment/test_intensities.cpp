// The compact segmentation state (issue 23): 16-bit intensity codes, the bias correction into them, the
// mask-free clustered region and the in-place marked sweep.
#include <catch2/catch.hpp>
#include <hewmesh/segment/bias_field.h>
#include <hewmesh/segment/cvt_assign.h>
#include <hewmesh/segment/cvt_input.h>
#include <hewmesh/segment/ring_counts.h>

#include <cmath>
#include <random>

#include "../segment_phantom.h"

using namespace hewmesh;

TEST_CASE("intensity codes round to the nearest of 65536 steps over the range, clamp outside it and keep 8-bit values apart", "[segment][intensities]") {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 2.5f);
  std::vector<float> v(10000);
  for (float& x : v) x = u(rng);
  v.push_back(-1.0f);
  v.push_back(7.0f);
  v.push_back(std::nanf(""));
  const segment::Intensities q = segment::encode_intensities(v, 2.5);
  REQUIRE(q.size() == v.size());
  CHECK(q.step() == Approx(2.5 / 65535));
  for (std::size_t i = 0; i < 10000; ++i) CHECK(std::abs(q[i] - v[i]) <= 0.5f * q.step() * 1.0001f);
  CHECK(q[10000] == 0.0f);                   // below the range: 0
  CHECK(q[10001] == Approx(2.5).epsilon(1e-6));  // above: the top code
  CHECK(q[10002] == 0.0f);                   // NaN: 0
  // Every 8-bit value scaled to [0, 1] has its own code, and the codes keep their order.
  std::vector<float> bytes(256);
  for (int b = 0; b < 256; ++b) bytes[std::size_t(b)] = float(b) / 255.0f;
  const segment::Intensities qb = segment::encode_intensities(bytes, 1.0);
  for (int b = 1; b < 256; ++b) CHECK(qb.codes()[std::size_t(b)] > qb.codes()[std::size_t(b - 1)]);
  CHECK(segment::decode_intensities(qb).size() == 256);
}

TEST_CASE("an unmasked input stores no flags, and every voxel counts as clustered", "[segment][intensities]") {
  auto ph = test::make_phantom(12, 2.0);
  const segment::CvtInput in = segment::prepare_cvt_input(ph.image, nullptr);
  CHECK(in.inside.all());
  CHECK(in.clustered == ph.image.grid.voxel_count());
  LabelVolume mask(ph.image.grid, 0);
  const auto a = static_cast<std::size_t>(ph.image.grid.index(6, 6, 6)), b = static_cast<std::size_t>(ph.image.grid.index(1, 6, 6));
  REQUIRE(ph.image.data[a] != ph.image.data[b]);
  mask.data[a] = mask.data[b] = 1;
  const segment::CvtInput masked = segment::prepare_cvt_input(ph.image, &mask);
  CHECK_FALSE(masked.inside.all());
  CHECK(masked.inside[a]);
  CHECK(masked.inside[b]);
  CHECK_FALSE(masked.inside[a + 1]);
  CHECK(masked.clustered == 2);
}

TEST_CASE("the bias correction keeps g = f / b within a code, g = 0 exactly where f = 0, and copies nothing for b = 1", "[segment][intensities][bias]") {
  auto ph = test::make_phantom(24, 3.0, 1.0);
  const segment::CvtInput in = segment::prepare_cvt_input(ph.image, nullptr);
  segment::BiasField field;
  field.degree = 2;
  field.terms = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {1, 1, 0}};
  field.coefficients = {0.0, 0.3, -0.2, 0.1};
  double bmin = 0, bmax = 0;
  const segment::Intensities g = segment::correct_bias(in.grid, field, in.f, in.inside, &bmin, &bmax, 2);
  REQUIRE(g.size() == in.f.size());
  CHECK(bmin < 1.0);
  CHECK(bmax > 1.0);
  // The field's value from the correction itself: b = f / g away from 0, within the two codes' rounding.
  int64_t zeros = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    CHECK((g[i] == 0.0f) == (in.f[i] == 0.0f));
    zeros += in.f[i] == 0.0f;
    if (in.f[i] > 0.1f) {
      const double b = double(in.f[i]) / double(g[i]);
      CHECK(b >= bmin * (1 - 1e-3));
      CHECK(b <= bmax * (1 + 1e-3));
    }
  }
  CHECK(zeros > 0);
  CHECK(segment::correct_bias(in.grid, segment::BiasField{}, in.f, in.inside, &bmin, &bmax, 2).empty());
  CHECK(bmin == 1.0);
}

TEST_CASE("the in-place marked sweep gives the two-array sweep's labels and counts, for omega 1 and 2 and with a mask", "[segment][intensities]") {
  auto ph = test::make_phantom(20, 9.0, 0.4);
  LabelVolume mask(ph.image.grid, 1);
  for (std::size_t i = 0; i < mask.data.size(); i += 7) mask.data[i] = 0;
  for (const LabelVolume* m : std::vector<const LabelVolume*>{nullptr, &mask})
    for (int omega : {1, 2}) {
      const segment::CvtInput in = segment::prepare_cvt_input(ph.image, m);
      const auto n = in.f.size();
      const std::vector<float> c = {0.02f, 0.3f, 0.62f, 0.88f};
      std::vector<uint8_t> a(n, 0), next(n, 0), b(n, 0);
      segment::cvt_assign(in, in.f, nullptr, {}, c, a, next, 2);
      a.swap(next);
      segment::cvt_assign_marked(in, in.f, nullptr, {}, c, b, 3);
      segment::clear_label_marks(b, 2);
      REQUIRE(a == b);
      segment::RingCounts ca(in.grid, in.inside, 4, omega, 2), cb(in.grid, in.inside, 4, omega, 1);
      ca.recount(a);
      cb.recount(b);
      const auto table = segment::edge_weight_table(0.05, ca.ring_size());
      std::vector<float> cc = c;
      for (int round = 0; round < 4; ++round) {
        cc[1] += 0.01f;  // the generators move between sweeps, as in the iteration
        const int64_t na = segment::cvt_assign(in, in.f, &ca, table, cc, a, next, 2);
        ca.apply_changes(a, next);
        a.swap(next);
        const int64_t nb = segment::cvt_assign_marked(in, in.f, &cb, table, cc, b, 3);
        cb.apply_marked_changes(b);
        INFO("omega " << omega << " mask " << (m != nullptr) << " round " << round);
        CHECK(na == nb);
        CHECK(a == b);
        CHECK(ca.counts() == cb.counts());
      }
    }
}
