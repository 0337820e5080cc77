// The one CVT iteration loop (run_segmentation, cvt_loop.h) and its seam (CvtSteps, cvt_steps.h): the
// order in which it calls a driver's steps, that segment_volume is that loop on the CPU steps, and its
// stopping rules seen from a driver whose energies are scripted.
#include <catch2/catch.hpp>
#include <hewmesh/segment/cvt_loop.h>
#include <hewmesh/segment/cvt_steps.h>
#include <hewmesh/segment/segment.h>

#include <algorithm>
#include <numeric>
#include <span>
#include <string>
#include <vector>

#include "segment_phantom.h"

using namespace hewmesh;

namespace {

// The CPU steps with every call logged: I assign_initial, S sums, R reassign, V reassign with class
// offsets (the volume-unbiased assignment), G set_intensities, L labels; `changed` adds up what the
// iteration's reassignments returned.
struct LoggedSteps {
  std::string calls;
  int64_t changed = 0;
  segment::CvtSteps wrap(const segment::CvtSteps& inner) {
    segment::CvtSteps s;
    s.assign_initial = [this, inner](std::span<const float> c) {
      calls += 'I';
      inner.assign_initial(c);
    };
    s.reassign = [this, inner](std::span<const float> c, std::span<const float> offsets) {
      calls += offsets.empty() ? 'R' : 'V';
      const int64_t n = inner.reassign(c, offsets);
      if (offsets.empty()) changed += n;
      return n;
    };
    s.sums = [this, inner](std::span<const float> c) {
      calls += 'S';
      return inner.sums(c);
    };
    s.set_intensities = [this, inner](segment::IntensityView g) {
      calls += 'G';
      inner.set_intensities(g);
    };
    s.labels = [this, inner] {
      calls += 'L';
      return inner.labels();
    };
    s.report = inner.report;
    return s;
  }
};

std::size_t count_of(const std::string& s, char c) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), c)); }

}  // namespace

TEST_CASE("the loop calls a driver's steps in the documented order and segment_volume is that loop on the CPU steps", "[segment]") {
  auto ph = test::make_phantom(24, 8.0, 0.3);
  struct Case {
    segment::SegmentMethod method;
    bool bias;
    int max_iterations;
    double tolerance;
  };
  for (const Case& k : {Case{segment::SegmentMethod::HEWCVT, true, 50, 1e-4}, Case{segment::SegmentMethod::KMeans, false, 50, 1e-4},
                        Case{segment::SegmentMethod::EWCVT, true, 3, 0.0}}) {
    segment::SegmentParams p;
    p.method = k.method;
    p.bias = k.bias;
    p.bias_iterations = 4;
    p.max_iterations = k.max_iterations;
    p.tolerance = k.tolerance;  // 0: never converged, the run ends at max_iterations
    p.threads = 2;
    segment::CvtStart start = segment::start_segmentation(ph.image, nullptr, p);
    LoggedSteps log;
    const segment::SegmentResult r =
        segment::run_segmentation(start, p, log.wrap(segment::cpu_cvt_steps(start.input, p, start.edge_table, start.threads)));
    const int t = r.report.iterations;
    INFO(to_string(k.method) << " bias " << k.bias << ": calls " << log.calls);
    REQUIRE(t >= 2);
    // One initial assignment first, one sum per iteration, a reassignment between two sums and none after
    // the last; the intensities are set after each refit (t ≤ bias_iterations), after reading the labels.
    CHECK(log.calls.front() == 'I');
    CHECK(count_of(log.calls, 'I') == 1);
    CHECK(count_of(log.calls, 'S') == static_cast<std::size_t>(t));
    CHECK(count_of(log.calls, 'R') == static_cast<std::size_t>(t - 1));
    CHECK(log.calls.find('R', log.calls.rfind('S')) == std::string::npos);
    // The volume-unbiased assignment's sweeps come after the last sums, each followed by reading the labels.
    CHECK(count_of(log.calls, 'V') == static_cast<std::size_t>(r.report.volume_rounds));
    if (r.report.volume_rounds) CHECK(log.calls.find('V') > log.calls.rfind('S'));
    for (std::size_t i = 0; i < log.calls.size(); ++i)
      if (log.calls[i] == 'V') CHECK(log.calls.substr(i + 1, 1) == "L");
    std::string sweeps;
    for (char c : log.calls)
      if (c == 'S' || c == 'R') sweeps += c;
    for (std::size_t i = 0; i + 1 < sweeps.size(); ++i) CHECK(sweeps[i] != sweeps[i + 1]);
    const std::size_t refits = k.bias ? static_cast<std::size_t>(std::min(t, p.bias_iterations)) : 0;
    CHECK(count_of(log.calls, 'G') == refits);
    if (refits) CHECK(log.calls.find("LG") != std::string::npos);
    CHECK(log.changed == std::accumulate(r.report.changed_history.begin(), r.report.changed_history.end(), int64_t{0}));
    if (k.tolerance == 0) CHECK((t == k.max_iterations && !r.report.converged));
    // The same labels and report as segment_volume.
    const segment::SegmentResult direct = segment::segment_volume(ph.image, nullptr, p);
    CHECK(r.labels.data == direct.labels.data);
    CHECK(r.report.energy_history == direct.report.energy_history);
    CHECK(r.report.centroids == direct.report.centroids);
    CHECK(r.report.device == "cpu-reference");
  }
}

TEST_CASE("the loop stops on a flat energy, on a 2-cycle of the energy, and not before either", "[segment]") {
  auto ph = test::make_phantom(12, 3.0);
  segment::SegmentParams p;
  p.bias = false;
  p.threads = 2;
  p.merge = false;
  p.pv_volumes = false;  // the scripted driver's labels do not move
  auto run = [&](std::vector<double> energies) {
    segment::CvtStart start = segment::start_segmentation(ph.image, nullptr, p);
    const std::vector<uint8_t> labels(start.input.f.size(), 0);
    std::size_t next = 0;
    segment::CvtSteps s;
    s.assign_initial = [](std::span<const float>) {};
    s.reassign = [](std::span<const float>, std::span<const float>) { return int64_t{5}; };
    s.sums = [&](std::span<const float> c) {
      segment::CvtSums sums;
      sums.energy = energies.at(next++);
      sums.weighted_sum.assign(c.size(), 0.0);
      sums.weight.assign(c.size(), 0.0);  // no weight: the centroids stay
      return sums;
    };
    s.set_intensities = [](segment::IntensityView) {};
    s.labels = [&] { return std::span<const uint8_t>(labels); };
    return segment::run_segmentation(start, p, s).report;
  };
  // |E_t − E_{t−1}| / E_{t−1} < 1e-4 at the third iteration.
  segment::SegmentReport flat = run({100.0, 80.0, 79.999, 1.0});
  CHECK(flat.iterations == 3);
  CHECK(flat.converged);
  CHECK(flat.changed_history == std::vector<int64_t>{5, 5, 0});
  // E alternates: the 2-cycle test stops at the fourth.
  segment::SegmentReport cycle = run({100.0, 80.0, 79.0, 80.0001, 1.0});
  CHECK(cycle.iterations == 4);
  CHECK(cycle.converged);
  // A steady decrease runs to max_iterations, unconverged, with no reassignment after the last sums.
  p.max_iterations = 4;
  segment::SegmentReport falling = run({100.0, 80.0, 70.0, 65.0});
  CHECK(falling.iterations == 4);
  CHECK_FALSE(falling.converged);
  CHECK(falling.changed_history == std::vector<int64_t>{5, 5, 5, 0});
  CHECK(falling.final_energy == 65.0);
}

TEST_CASE("segment_volume taking the image over frees it and gives the same labels and report", "[segment]") {
  auto ph = test::make_phantom(20, 6.0, 0.2);
  segment::SegmentParams p;
  p.threads = 2;
  const segment::SegmentResult kept = segment::segment_volume(ph.image, nullptr, p);
  Volume image = ph.image;
  const segment::SegmentResult owned = segment::segment_volume(std::move(image), nullptr, p);
  CHECK(image.data.empty());
  CHECK(owned.labels.data == kept.labels.data);
  CHECK(owned.report.energy_history == kept.report.energy_history);
  CHECK(owned.report.centroids == kept.report.centroids);
}
