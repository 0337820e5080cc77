// Model selection of the bias field (bias_selection.h, SegmentParams::bias_select, `--bias auto`) on
// generated phantoms: a known smooth multiplicative field is taken, no field is declined, and an intensity
// that varies across the volume in one tissue only (anatomy) is not taken for a field.
#include <catch2/catch.hpp>
#include <hewmesh/segment/bias_field.h>
#include <hewmesh/segment/bias_selection.h>
#include <hewmesh/segment/cvt_input.h>
#include <hewmesh/segment/segment.h>
#include <hewmesh/segment/segmentation_metrics.h>

#include <cmath>
#include <random>
#include <vector>

#include "segment_phantom.h"

using namespace hewmesh;

namespace {

double sa_of(const segment::SegmentResult& r, const test::Phantom& p) {
  return segment::evaluate_segmentation(r.labels, p.truth, nullptr, 4).sa;
}

segment::SegmentParams mode(bool bias, bool select) {
  segment::SegmentParams p;
  p.bias = bias;
  p.bias_select = select;
  p.threads = 2;
  return p;
}

// The phantom's labels and intensities with class `k`'s intensity multiplied by 1 + amplitude · x (x the
// scaled grid coordinate in [−1, 1]): a trend in one tissue, no multiplicative field.
test::Phantom with_class_trend(int n, double sigma, int k, double amplitude, uint32_t seed) {
  test::Phantom p = test::make_phantom(n, 0.0);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const uint16_t l = p.truth.at(x, y, z);
        if (l == 0) continue;
        const double t = 2.0 * x / (n - 1) - 1.0;
        const double mean = 30.0 * l * (l == k ? 1.0 + amplitude * t : 1.0);
        p.image.at(x, y, z) = static_cast<float>(mean + noise(rng));
      }
  return p;
}

// Selection on the truth partition with the true class means (in the [0, 1] units of the input).
segment::BiasSelection select_on_truth(const test::Phantom& ph) {
  const segment::CvtInput in = segment::prepare_cvt_input(ph.image, nullptr);
  std::vector<uint8_t> labels(ph.truth.data.begin(), ph.truth.data.end());
  std::vector<float> c;
  for (int k = 0; k < 4; ++k) c.push_back(static_cast<float>((30.0 * k - in.lo) / (in.hi - in.lo)));
  c[0] = 0;
  segment::BiasFieldParams fit;
  fit.threads = 2;
  return segment::select_bias_field(in.grid, in.f, in.inside, labels, c, segment::BiasField{}, fit, {});
}

std::string scores(const segment::BiasSelection& s) {
  std::string out = s.reason;
  for (const auto& c : s.candidates)
    out += "\n  degree " + std::to_string(c.degree) + ": held-out " + std::to_string(c.heldout_gain) + ", cross-class " +
           std::to_string(c.cross_class_gain);
  return out;
}

}  // namespace

TEST_CASE("auto selection takes a known smooth field: a degree above 0, the SA of the forced field", "[segment][bias]") {
  auto ph = test::make_phantom(40, 3.0, 1.2);  // 1 ± 60% linear-plus-quadratic field
  const segment::BiasSelection s = select_on_truth(ph);
  INFO(scores(s));
  CHECK(s.degree >= 2);
  CHECK(s.classes_scored >= 2);
  CHECK(s.candidates.at(std::size_t(s.degree)).cross_class_gain > 0);
  CHECK(s.field.log_sd > 0.05);
  const segment::SegmentResult on = segment::segment_volume(ph.image, nullptr, mode(true, false));
  const segment::SegmentResult off = segment::segment_volume(ph.image, nullptr, mode(false, false));
  const segment::SegmentResult autop = segment::segment_volume(ph.image, nullptr, mode(true, true));
  INFO("SA off " << sa_of(off, ph) << " on " << sa_of(on, ph) << " auto " << sa_of(autop, ph) << "; " << autop.report.bias_reason);
  CHECK(autop.report.bias_mode == "auto");
  CHECK(autop.report.bias_degree > 0);
  CHECK(autop.report.bias_degree_history.back() > 0);
  CHECK(sa_of(autop, ph) >= sa_of(on, ph) - 0.3);
  CHECK(sa_of(autop, ph) > sa_of(off, ph) + 3.0);
}

TEST_CASE("auto selection declines a field the data do not have", "[segment][bias]") {
  auto ph = test::make_phantom(40, 3.0, 0.0);
  const segment::BiasSelection s = select_on_truth(ph);
  INFO(scores(s));
  CHECK(s.degree == 0);
  CHECK_FALSE(s.field.fitted());
  const segment::SegmentResult autop = segment::segment_volume(ph.image, nullptr, mode(true, true));
  const segment::SegmentResult off = segment::segment_volume(ph.image, nullptr, mode(false, false));
  INFO(autop.report.bias_reason);
  CHECK(autop.report.bias_degree_history.back() == 0);
  CHECK(autop.report.bias_min == 1.0);
  CHECK(autop.report.bias_max == 1.0);
  CHECK(sa_of(autop, ph) >= sa_of(off, ph) - 0.3);
}

TEST_CASE("a slow intensity trend in one tissue only is not taken for a multiplicative field", "[segment][bias]") {
  // Class 2 ("GM") is 15% darker on one side and 15% brighter on the other; the other classes are flat.
  // Fitted on all classes, a field follows class 2 (its spatial held-out gain is positive), but a field
  // fitted on the other tissues does not predict class 2 and the class-2 trend costs the others.
  auto ph = with_class_trend(48, 2.0, 2, 0.15, 5);
  const segment::BiasSelection s = select_on_truth(ph);
  INFO(scores(s));
  CHECK(s.degree == 0);
  CHECK(s.candidates.at(1).heldout_gain > 0);
  CHECK(s.candidates.at(1).cross_class_gain < 0);
  const segment::SegmentResult autop = segment::segment_volume(ph.image, nullptr, mode(true, true));
  INFO(autop.report.bias_reason);
  CHECK(autop.report.bias_degree_history.back() == 0);
  // The same trend in every tissue is a field.
  auto all = test::make_phantom(48, 2.0, 0.0);
  for (int z = 0; z < 48; ++z)
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 48; ++x) all.image.at(x, y, z) *= static_cast<float>(1.0 + 0.15 * (2.0 * x / 47 - 1.0));
  CHECK(select_on_truth(all).degree >= 1);
}

TEST_CASE("with one tissue class the spatial score decides and the selection says the two cannot be told apart", "[segment][bias]") {
  // A ball of one tissue on a zero background: no second class to check a field against.
  const int n = 32;
  Grid g = Grid::axis_aligned({n, n, n}, {1, 1, 1});
  test::Phantom ph{Volume(g), LabelVolume(g, 0)};
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 2.0);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double dx = (x - 15.5) / n, dy = (y - 15.5) / n, dz = (z - 15.5) / n;
        if (dx * dx + dy * dy + dz * dz > 0.16) continue;
        ph.truth.at(x, y, z) = 1;
        ph.image.at(x, y, z) = static_cast<float>(60.0 * (1.0 + 0.3 * dx) + noise(rng));
      }
  const segment::CvtInput in = segment::prepare_cvt_input(ph.image, nullptr);
  std::vector<uint8_t> labels(ph.truth.data.begin(), ph.truth.data.end());
  const std::vector<float> c{0.0f, static_cast<float>((60.0 - in.lo) / (in.hi - in.lo))};
  segment::BiasFieldParams fit;
  fit.threads = 2;
  const segment::BiasSelection s = segment::select_bias_field(in.grid, in.f, in.inside, labels, c, segment::BiasField{}, fit, {});
  INFO(scores(s));
  CHECK(s.classes_scored == 1);
  CHECK(s.degree >= 1);
  CHECK(s.reason.find("cannot be told apart") != std::string::npos);
}

TEST_CASE("the selection's gains and field do not depend on the thread count", "[segment][bias]") {
  auto ph = test::make_phantom(40, 3.0, 1.2);
  const segment::CvtInput in = segment::prepare_cvt_input(ph.image, nullptr);
  std::vector<uint8_t> labels(ph.truth.data.begin(), ph.truth.data.end());
  std::vector<float> c;
  for (int k = 0; k < 4; ++k) c.push_back(static_cast<float>((30.0 * k - in.lo) / (in.hi - in.lo)));
  c[0] = 0;
  std::vector<segment::BiasSelection> s;
  for (int t : {1, 2, 3}) {
    segment::BiasFieldParams fit;
    fit.threads = t;
    s.push_back(segment::select_bias_field(in.grid, in.f, in.inside, labels, c, segment::BiasField{}, fit, {}));
  }
  for (std::size_t i = 1; i < s.size(); ++i) {
    CHECK(s[i].degree == s[0].degree);
    CHECK(s[i].field.coefficients == s[0].field.coefficients);
    REQUIRE(s[i].candidates.size() == s[0].candidates.size());
    for (std::size_t d = 0; d < s[0].candidates.size(); ++d) {
      CHECK(s[i].candidates[d].heldout_gain == s[0].candidates[d].heldout_gain);
      CHECK(s[i].candidates[d].cross_class_gain == s[0].candidates[d].cross_class_gain);
    }
  }
}
