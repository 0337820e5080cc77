// CVT segmentation (k-means, EWCVT-3D, HEWCVT-3D) on generated phantoms: accuracy, label order, masks,
// the harmonic centroid update, initialisations, bias-field correction and bad input.
#include <catch2/catch.hpp>
#include <hewmesh/error.h>
#include <hewmesh/segment/bias_field.h>
#include <hewmesh/segment/cvt_assign.h>
#include <hewmesh/segment/cvt_convergence.h>
#include <hewmesh/segment/cvt_input.h>
#include <hewmesh/segment/cvt_update.h>
#include <hewmesh/segment/edge_lambda.h>
#include <hewmesh/segment/initial_centroids.h>
#include <hewmesh/segment/kmeans_1d.h>
#include <hewmesh/segment/merge_segments.h>
#include <hewmesh/segment/segment.h>
#include <hewmesh/segment/segmentation_metrics.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "segment_phantom.h"

using namespace hewmesh;

namespace {
double sa_of(const segment::SegmentResult& r, const test::Phantom& p) {
  return segment::evaluate_segmentation(r.labels, p.truth, nullptr, 4).sa;
}
// bias: the field forced on (--bias on); the data-selected field has its own tests (test_bias_selection.cpp).
// These tests are about the iteration on the given intensities: the noise filter, which would smooth the
// noisier phantoms first, is off (it has its own tests, test_noise_filter.cpp).
segment::SegmentParams params(segment::SegmentMethod m, bool bias = false) {
  segment::SegmentParams p;
  p.method = m;
  p.noise_filter_target = 0;
  p.bias = bias;
  p.bias_select = false;
  p.threads = 2;
  return p;
}
}  // namespace

TEST_CASE("all three methods recover a low-noise phantom with labels sorted by intensity", "[segment]") {
  auto ph = test::make_phantom(40, 3.0);
  for (auto m : {segment::SegmentMethod::KMeans, segment::SegmentMethod::EWCVT, segment::SegmentMethod::HEWCVT}) {
    INFO(to_string(m));
    segment::SegmentResult r = segment::segment_volume(ph.image, nullptr, params(m));
    CHECK(sa_of(r, ph) > 99.5);
    REQUIRE(r.report.centroids.size() == 4);
    for (int k = 1; k < 4; ++k) CHECK(r.report.centroids[static_cast<std::size_t>(k)] > r.report.centroids[static_cast<std::size_t>(k - 1)]);
    CHECK(r.report.centroids[3] == Approx(90.0).margin(2.0));
    CHECK(r.report.iterations >= 2);
    CHECK(r.report.energy_history.size() == static_cast<std::size_t>(r.report.iterations));
  }
}

TEST_CASE("the edge-weighted term removes noise: EWCVT and HEWCVT beat k-means by 2 points at high noise", "[segment]") {
  auto ph = test::make_phantom(40, 14.0);  // class step 30, sigma 14: k-means mislabels ~30% of the object
  const double km = sa_of(segment::segment_volume(ph.image, nullptr, params(segment::SegmentMethod::KMeans)), ph);
  segment::SegmentParams ew_p = params(segment::SegmentMethod::EWCVT), hew_p = params(segment::SegmentMethod::HEWCVT);
  ew_p.lambda = hew_p.lambda = 0.03;  // noise sigma 0.16 of the range: the edge term must match sigma²
  const double ew = sa_of(segment::segment_volume(ph.image, nullptr, ew_p), ph);
  const double hew = sa_of(segment::segment_volume(ph.image, nullptr, hew_p), ph);
  INFO("kmeans " << km << " ewcvt " << ew << " hewcvt " << hew);
  CHECK(ew > km + 2.0);
  CHECK(hew > km + 2.0);
}

TEST_CASE("HEWCVT's weighted-mean update lowers the harmonic energy for a fixed partition", "[segment]") {
  auto ph = test::make_phantom(24, 8.0);
  segment::SegmentParams p = params(segment::SegmentMethod::HEWCVT);
  segment::CvtInput in = segment::prepare_cvt_input(ph.image, nullptr);
  std::vector<float> c = {0.05f, 0.2f, 0.5f, 0.8f};
  std::vector<uint8_t> labels(in.f.size()), next(in.f.size());
  std::vector<int64_t> changed;
  segment::cvt_assign(in, in.f, nullptr, {}, c, labels, next, changed, 2);
  segment::RingCounts counts(in.grid, in.inside, 4, 3, 2);
  counts.recount(next);
  auto table = segment::edge_weight_table(0.01, counts.ring_size());
  double e = std::numeric_limits<double>::infinity();
  for (int it = 0; it < 6; ++it) {
    segment::CvtSums s = segment::cvt_update(segment::SegmentMethod::HEWCVT, in, in.f, &counts, table, c, next, 2);
    CHECK(s.energy <= e * (1 + 1e-9));
    e = s.energy;
    c = segment::centroids_from_sums(s, c);
  }
}

TEST_CASE("a zero distance to a generator is guarded: exact-valued voxels keep the energy finite", "[segment]") {
  // Three exact intensities (no noise): many voxels sit exactly on their generator.
  auto ph = test::make_phantom(20, 0.0);
  segment::SegmentResult r = segment::segment_volume(ph.image, nullptr, params(segment::SegmentMethod::HEWCVT));
  CHECK(std::isfinite(r.report.final_energy));
  CHECK(sa_of(r, ph) == Approx(100.0));
}

TEST_CASE("random initialisation is reproducible per seed and most seeds reach the deterministic minimum", "[segment]") {
  auto ph = test::make_phantom(28, 8.0);
  segment::SegmentParams p = params(segment::SegmentMethod::HEWCVT);
  // The paper's raw random start (bias off) at λ = 0.01, where most seeds reach the deterministic minimum
  // (the bias-on start is robust, see the tests below). Every voxel in the update: interior centroids would
  // use the converged start too.
  p.lambda = 0.01;
  p.interior_centroids = false;
  const double reference = segment::segment_volume(ph.image, nullptr, p).report.final_energy;
  p.init = segment::SegmentInit::Random;
  std::vector<double> energies;
  int near = 0;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    p.seed = seed;
    energies.push_back(segment::segment_volume(ph.image, nullptr, p).report.final_energy);
    near += std::abs(energies.back() - reference) < 0.01 * reference;
  }
  p.seed = 3;
  CHECK(segment::segment_volume(ph.image, nullptr, p).report.final_energy == energies[2]);
  CHECK(near >= 4);
}

TEST_CASE("with the bias field on, random seeds are converged by 1D k-means to one start", "[segment][bias]") {
  auto ph = test::make_phantom(28, 6.0, 0.4);
  segment::CvtInput in = segment::prepare_cvt_input(ph.image, nullptr);
  segment::SegmentParams p = params(segment::SegmentMethod::HEWCVT, true);
  p.init = segment::SegmentInit::Random;
  std::vector<std::vector<float>> starts;
  std::vector<double> energies;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    p.seed = seed;
    starts.push_back(segment::initial_centroids(in, p));
    energies.push_back(segment::segment_volume(ph.image, nullptr, p).report.final_energy);
  }
  for (std::size_t s = 1; s < starts.size(); ++s)
    for (std::size_t k = 0; k < starts[0].size(); ++k) CHECK(starts[s][k] == starts[0][k]);  // one start
  CHECK(segment::segmentation_coefficient_of_variation(energies) < 0.01);
  // A 1D k-means fixed point: Lloyd from it moves no centroid by more than a bin.
  const std::vector<float> again = segment::kmeans_1d_refine(in, starts[0]);
  for (std::size_t k = 0; k < again.size(); ++k) CHECK(again[k] == Approx(starts[0][k]).margin(2.0 / 4096));
  // Without the bias field but with HEWCVT's interior centroids (the default): the same converged start.
  p.bias = false;
  p.seed = 1;
  const std::vector<float> off = segment::initial_centroids(in, p);
  for (std::size_t k = 0; k < off.size(); ++k) CHECK(off[k] == starts[0][k]);
  // Without either (the paper's update) the random intensities are the paper's init, unrefined.
  p.interior_centroids = false;
  const std::vector<float> raw = segment::initial_centroids(in, p);
  CHECK(raw == segment::random_start(in, p.classes, 1, 0));
  bool differs = false;
  for (std::size_t k = 0; k < raw.size(); ++k) differs = differs || std::abs(raw[k] - starts[0][k]) > 1e-4f;
  CHECK(differs);
}

TEST_CASE("the random start is L distinct clustered intensities, reproducible per seed, and candidates only lower its k-means energy", "[segment]") {
  auto ph = test::make_phantom(24, 8.0, 0.3);
  segment::CvtInput in = segment::prepare_cvt_input(ph.image, nullptr);
  auto sse = [&](const std::vector<float>& c) {  // 1D k-means energy over the voxels
    double e = 0;
    for (std::size_t i = 0; i < in.f.size(); ++i) {
      double best = 1e300;
      for (float ck : c) best = std::min(best, double(in.f[i] - ck) * double(in.f[i] - ck));
      e += best;
    }
    return e;
  };
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    const std::vector<float> raw = segment::random_start(in, 4, seed, 0);
    REQUIRE(raw.size() == 4);
    CHECK(std::is_sorted(raw.begin(), raw.end()));
    CHECK(std::adjacent_find(raw.begin(), raw.end()) == raw.end());
    const std::vector<float> f = segment::decode_intensities(in.f);
    for (float v : raw) CHECK(std::find(f.begin(), f.end(), v) != f.end());
    CHECK(segment::random_start(in, 4, seed, 0) == raw);
    const std::vector<float> one = segment::random_start(in, 4, seed, 1), many = segment::random_start(in, 4, seed, 16);
    CHECK(segment::random_start(in, 4, seed, 16) == many);
    CHECK(sse(one) <= sse(raw) * (1 + 1e-9));
    CHECK(sse(many) <= sse(one) * (1 + 1e-3));
  }
}

TEST_CASE("with a mask only inside voxels are clustered, labelled 1..L, and outside is 0", "[segment]") {
  auto ph = test::make_phantom(30, 3.0);
  LabelVolume mask(ph.image.grid, 0);
  for (std::size_t i = 0; i < mask.data.size(); ++i) mask.data[i] = ph.truth.data[i] != 0;
  segment::SegmentParams p = params(segment::SegmentMethod::HEWCVT);
  p.classes = 3;
  segment::SegmentResult r = segment::segment_volume(ph.image, &mask, p);
  int64_t wrong = 0;
  for (std::size_t i = 0; i < mask.data.size(); ++i) {
    if (!mask.data[i]) CHECK(r.labels.data[i] == 0);
    else wrong += r.labels.data[i] != ph.truth.data[i];
  }
  CHECK(r.report.clustered_voxels == static_cast<int64_t>(std::count(mask.data.begin(), mask.data.end(), 1)));
  CHECK(double(wrong) < 0.01 * double(r.report.clustered_voxels));
}

TEST_CASE("joint bias-field estimation recovers tissues under a 1 ± 60% non-uniformity", "[segment][bias]") {
  auto ph = test::make_phantom(40, 3.0, 1.2);
  const double off = sa_of(segment::segment_volume(ph.image, nullptr, params(segment::SegmentMethod::HEWCVT, false)), ph);
  segment::SegmentResult on = segment::segment_volume(ph.image, nullptr, params(segment::SegmentMethod::HEWCVT, true));
  INFO("bias off " << off << " on " << sa_of(on, ph));
  CHECK(sa_of(on, ph) > 98.5);
  CHECK(sa_of(on, ph) > off + 3.0);
  CHECK(on.report.bias_max / on.report.bias_min > 1.3);
}

TEST_CASE("no isolated speck below the merge size survives segmentation", "[segment][merge]") {
  auto ph = test::make_phantom(32, 12.0);
  segment::SegmentParams p = params(segment::SegmentMethod::KMeans);  // k-means leaves many specks to merge
  p.min_segment_voxels = 10;
  segment::SegmentResult r = segment::segment_volume(ph.image, nullptr, p);
  CHECK(r.report.merged_segments > 0);
  // Re-run the merge on the result: nothing left to merge.
  std::vector<uint8_t> l(r.labels.data.begin(), r.labels.data.end()), inside(l.size(), 1);
  CHECK(segment::merge_small_segments(r.labels.grid, l, inside, 4, 10).merged_segments == 0);
}

TEST_CASE("bad input is refused with InvalidInput errors", "[segment][errors]") {
  auto ph = test::make_phantom(12, 3.0);
  auto kind_of = [&](auto&& mutate, const Volume& img, const LabelVolume* mask) {
    segment::SegmentParams p = params(segment::SegmentMethod::HEWCVT);
    mutate(p);
    try {
      segment::segment_volume(img, mask, p);
    } catch (const Error& e) {
      return e.kind();
    }
    return ErrorKind::Internal;
  };
  auto none = [](segment::SegmentParams&) {};
  CHECK(kind_of([](segment::SegmentParams& p) { p.classes = 1; }, ph.image, nullptr) == ErrorKind::InvalidInput);
  CHECK(kind_of([](segment::SegmentParams& p) { p.classes = 256; }, ph.image, nullptr) == ErrorKind::InvalidInput);
  CHECK(kind_of([](segment::SegmentParams& p) { p.lambda = -0.1; }, ph.image, nullptr) == ErrorKind::InvalidInput);
  CHECK(kind_of([](segment::SegmentParams& p) { p.omega = 0; }, ph.image, nullptr) == ErrorKind::InvalidInput);
  CHECK(kind_of([](segment::SegmentParams& p) { p.omega = 11; }, ph.image, nullptr) == ErrorKind::InvalidInput);
  LabelVolume empty(ph.image.grid, 0);
  CHECK(kind_of(none, ph.image, &empty) == ErrorKind::InvalidInput);
  Volume flat(ph.image.grid, 5.0f);
  CHECK(kind_of(none, flat, nullptr) == ErrorKind::InvalidInput);
  Volume nan = ph.image;
  nan.data[17] = std::numeric_limits<float>::quiet_NaN();
  CHECK(kind_of(none, nan, nullptr) == ErrorKind::InvalidInput);
}

TEST_CASE("the per-iteration snapshot is the partition so far: at the last iteration it equals the unmerged output", "[segment]") {
  auto ph = test::make_phantom(28, 8.0);
  for (bool masked : {false, true}) {
    segment::SegmentParams p = params(segment::SegmentMethod::HEWCVT);
    p.merge = false;
    p.pv_volumes = false;  // the volume-unbiased assignment moves labels after the last iteration
    LabelVolume mask(ph.image.grid, 1);
    for (std::size_t i = 0; i < mask.data.size(); i += 7) mask.data[i] = 0;
    std::vector<LabelVolume> snaps;
    p.progress = [&](const segment::SegmentIteration& it) {
      REQUIRE(it.snapshot);
      snaps.push_back(it.snapshot());
    };
    segment::SegmentResult r = segment::segment_volume(ph.image, masked ? &mask : nullptr, p);
    INFO("masked " << masked);
    REQUIRE(snaps.size() == static_cast<std::size_t>(r.report.iterations));
    CHECK(snaps.back().data == r.labels.data);
    // The first snapshot already differs from the converged one somewhere (the iterations did something).
    CHECK(snaps.front().data != snaps.back().data);
  }
}

TEST_CASE("a 2-cycle of the energy ends the iteration, a steady decrease does not", "[segment]") {
  const std::vector<double> cycle{100.0, 80.0, 79.0, 79.5, 79.0001};
  CHECK(segment::energy_cycle_converged(cycle, 1e-4));
  const std::vector<double> falling{100.0, 80.0, 70.0, 65.0};
  CHECK_FALSE(segment::energy_cycle_converged(falling, 1e-4));
  CHECK_FALSE(segment::energy_cycle_converged(std::vector<double>{5.0, 5.0}, 1e-4));  // needs three energies
}

TEST_CASE("the noise estimate follows the phantom's Gaussian noise and ignores a smooth bias field", "[segment]") {
  for (double sigma : {2.0, 6.0}) {
    auto ph = test::make_phantom(48, sigma, 0.4);
    segment::CvtInput in = segment::prepare_cvt_input(ph.image, nullptr);
    segment::SegmentParams p = params(segment::SegmentMethod::HEWCVT);
    const double est = segment::estimate_noise_sigma(in, segment::initial_centroids(in, p)) * (in.hi - in.lo);
    INFO("sigma " << sigma << " estimated " << est);
    CHECK(est == Approx(sigma).epsilon(0.2));
  }
}

TEST_CASE("HEWCVT with the bias off raises lambda to 8 noise-sigma squared, never below the default", "[segment]") {
  const double def = segment::default_lambda(segment::SegmentMethod::HEWCVT);
  for (double sigma : {3.0, 14.0}) {
    auto ph = test::make_phantom(32, sigma);
    segment::CvtInput in = segment::prepare_cvt_input(ph.image, nullptr);
    segment::SegmentParams p = params(segment::SegmentMethod::HEWCVT);  // bias off
    segment::SegmentReport r;
    const double lambda = segment::resolve_lambda(p, in, r);
    INFO("sigma " << sigma << " estimated " << r.noise_sigma << " lambda " << lambda);
    REQUIRE(r.noise_sigma > 0);
    CHECK(lambda == Approx(std::max(def, 8.0 * r.noise_sigma * r.noise_sigma)));
    if (sigma > 10) CHECK(lambda > 2 * def);  // noisy: the rule, not the floor
    else CHECK(lambda == def);               // quiet: the floor
    // The segmentation reports the λ it used.
    CHECK(segment::segment_volume(ph.image, nullptr, p).report.lambda == Approx(lambda));
    // Also with the field selected by the data (the default); not with the field forced on, not for EWCVT,
    // not with an explicit λ or the rule switched off.
    segment::SegmentReport r2;
    segment::SegmentParams q = p;
    q.bias = true;
    q.bias_select = true;
    CHECK(segment::resolve_lambda(q, in, r2) == Approx(lambda));
    q.bias_select = false;
    CHECK(segment::resolve_lambda(q, in, r2) == def);
    q = p;
    q.method = segment::SegmentMethod::EWCVT;
    CHECK(segment::resolve_lambda(q, in, r2) == segment::default_lambda(segment::SegmentMethod::EWCVT));
    q = p;
    q.lambda = 0.002;
    CHECK(segment::resolve_lambda(q, in, r2) == 0.002);
    q = p;
    q.lambda_noise_scale_no_bias = 0;
    CHECK(segment::resolve_lambda(q, in, r2) == def);
    // The explicit rule has no floor.
    q = p;
    q.lambda_noise_scale = 0.5;
    CHECK(segment::resolve_lambda(q, in, r2) == Approx(0.5 * r.noise_sigma * r.noise_sigma));
  }
  segment::SegmentParams bad = params(segment::SegmentMethod::HEWCVT);
  bad.lambda_noise_scale_no_bias = -1;
  CHECK_THROWS_AS(segment::validate_segment_params(bad), Error);
}

TEST_CASE("interior centroids: boundary voxels add to the energy but not to the centroid sums", "[segment][bias]") {
  auto ph = test::make_phantom(24, 4.0);
  segment::CvtInput in = segment::prepare_cvt_input(ph.image, nullptr);
  std::vector<uint8_t> labels(ph.truth.data.begin(), ph.truth.data.end());
  segment::RingCounts counts(in.grid, in.inside, 4, 1, 2);
  counts.recount(labels);
  const std::vector<float> table = segment::edge_weight_table(0.015, counts.ring_size());
  const std::vector<float> c = {0.0f, 0.3f, 0.6f, 0.9f};
  const segment::CvtSums all = segment::cvt_update(segment::SegmentMethod::HEWCVT, in, in.f, &counts, table, c, labels, 2, false);
  const segment::CvtSums inner = segment::cvt_update(segment::SegmentMethod::HEWCVT, in, in.f, &counts, table, c, labels, 2, true);
  CHECK(inner.energy == Approx(all.energy).epsilon(1e-12));
  int64_t boundary = 0;
  for (int64_t i = 0; i < in.grid.voxel_count(); ++i) boundary += counts.count(i, labels[static_cast<std::size_t>(i)]) != counts.valid(i);
  REQUIRE(boundary > 0);
  for (std::size_t k = 0; k < 4; ++k) CHECK(inner.weight[k] < all.weight[k]);
  // One class only: no voxel is on a boundary and the sums are the paper's.
  std::vector<uint8_t> one(labels.size(), 2);
  counts.recount(one);
  const segment::CvtSums a1 = segment::cvt_update(segment::SegmentMethod::HEWCVT, in, in.f, &counts, table, c, one, 2, false);
  const segment::CvtSums i1 = segment::cvt_update(segment::SegmentMethod::HEWCVT, in, in.f, &counts, table, c, one, 2, true);
  for (std::size_t k = 0; k < 4; ++k) CHECK(i1.weight[k] == a1.weight[k]);
  // On by default for HEWCVT with the bias field on or off; off only when asked (the paper's update) and
  // never for EWCVT or k-means.
  segment::SegmentParams p = params(segment::SegmentMethod::HEWCVT, true);
  CHECK(segment::interior_centroids(p));
  p.bias = false;
  CHECK(segment::interior_centroids(p));
  p.interior_centroids = false;
  CHECK_FALSE(segment::interior_centroids(p));
  p = params(segment::SegmentMethod::EWCVT, true);
  CHECK_FALSE(segment::interior_centroids(p));
  p = params(segment::SegmentMethod::EWCVT, false);
  CHECK_FALSE(segment::interior_centroids(p));
}

TEST_CASE("the bias degree rises to the strong degree only once a refined fit's log field spreads past the threshold", "[segment][bias]") {
  const int n = 32;
  Grid g = Grid::axis_aligned({n, n, n}, {1, 1, 1});
  auto fit_degree = [&](double amplitude) {
    std::vector<float> f(static_cast<std::size_t>(g.voxel_count()));
    std::vector<uint8_t> inside(f.size(), 1), labels(f.size());
    const std::vector<float> c = {0.3f, 0.6f};
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
          const auto i = static_cast<std::size_t>(x + n * (y + n * z));
          labels[i] = (x / 8 + y / 8 + z / 8) % 2;  // a checkerboard of 8-voxel blocks
          const double t = 2.0 * x / (n - 1) - 1, u = 2.0 * y / (n - 1) - 1;
          f[i] = static_cast<float>(c[labels[i]] * std::exp(amplitude * (t + 0.5 * u * u)));
        }
    segment::BiasFieldParams bp;
    bp.threads = 2;
    const segment::Intensities fq = segment::encode_intensities(f, 1.5);
    segment::BiasField first = segment::fit_bias_field(g, fq, inside, labels, c, segment::BiasField{}, bp);
    segment::BiasField second = segment::fit_bias_field(g, fq, inside, labels, c, first, bp);
    segment::BiasField third = segment::fit_bias_field(g, fq, inside, labels, c, second, bp);
    CHECK(first.degree == bp.degree);  // the first fit has no previous field: never raised
    CHECK(second.refined);
    INFO("amplitude " << amplitude << " log sd " << second.log_sd);
    return std::make_pair(second.log_sd, third.degree);
  };
  const auto weak = fit_degree(0.03), strong = fit_degree(0.15);
  CHECK(weak.first < 0.05);
  CHECK(weak.second == 3);
  CHECK(strong.first > 0.05);
  CHECK(strong.second == 5);
}
