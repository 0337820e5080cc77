// Partial-volume class volumes (pv_volumes.h) and the volume-unbiased assignment (volume_assignment.h,
// SegmentParams::pv_volumes) on blurred two-class volumes with known voxel-centre truth.
#include <catch2/catch.hpp>
#include <hewmesh/segment/cvt_input.h>
#include <hewmesh/segment/pv_volumes.h>
#include <hewmesh/segment/segment.h>
#include <hewmesh/segment/volume_assignment.h>

#include <cmath>
#include <random>
#include <span>
#include <string>
#include <vector>

using namespace hewmesh;

namespace {

// n³ voxels, two classes of intensity ca < cb, the voxel-centre truth labels (0 = class a, 1 = class b)
// and the crisp count of class a. frac(x, y, z): the fraction of class a after the blur; inside(x, y, z):
// whether the voxel centre is in class a. The image mixes the two linearly, plus Gaussian noise.
struct Blurred {
  Volume image;
  LabelVolume truth;
  int64_t a_voxels = 0;
};

template <class Frac, class Inside>
Blurred blurred(int n, double ca, double cb, double sigma, uint32_t seed, Frac&& frac, Inside&& inside) {
  Grid g = Grid::axis_aligned({n, n, n}, {1, 1, 1});
  Blurred b{Volume(g), LabelVolume(g, 0), 0};
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double a = frac(x, y, z);
        const bool in = inside(x, y, z);
        b.truth.at(x, y, z) = in ? 0 : 1;
        b.a_voxels += in;
        b.image.at(x, y, z) = static_cast<float>(a * ca + (1 - a) * cb + noise(rng));
      }
  return b;
}

// Φ(t / blur): the fraction of a half-space at signed depth t after a Gaussian blur of SD `blur`.
double phi(double t, double blur) { return 0.5 * std::erfc(-t / (blur * std::sqrt(2.0))); }

// A plane with an oblique unit normal (irrational components, so that the voxel centres sample every
// depth alike) through `offset` voxels along it: class a below it; blur 0.9 voxel.
Blurred step(int n, double offset, double sigma, uint32_t seed) {
  const double nx = 1.0, ny = 0.3183, nz = 0.2718, len = std::sqrt(nx * nx + ny * ny + nz * nz);
  auto depth = [=](int x, int y, int z) { return offset - (nx * x + ny * y + nz * z) / len; };
  return blurred(
      n, 40.0, 100.0, sigma, seed, [&](int x, int y, int z) { return phi(depth(x, y, z), 0.9); },
      [&](int x, int y, int z) { return depth(x, y, z) > 0; });
}

int64_t count_label(const LabelVolume& l, uint16_t v) {
  int64_t c = 0;
  for (auto x : l.data) c += x == v;
  return c;
}

segment::SegmentParams two_classes(bool pv) {
  segment::SegmentParams p;
  p.classes = 2;
  p.bias = false;
  p.pv_volumes = pv;
  p.threads = 2;
  return p;
}

}  // namespace

TEST_CASE("a blurred two-class step: each class's volume within 1% of the truth after the volume-unbiased assignment", "[segment][pv]") {
  for (double offset : {24.61, 34.43}) {  // about a 28/72 and a 50/50 split of a 48³ volume
    for (auto m : {segment::SegmentMethod::KMeans, segment::SegmentMethod::HEWCVT}) {
      const Blurred b = step(48, offset, 4.0, 11);
      segment::SegmentParams p = two_classes(true);
      p.method = m;
      const segment::SegmentResult r = segment::segment_volume(b.image, nullptr, p);
      const double a = double(count_label(r.labels, 0)), bb = double(count_label(r.labels, 1));
      const double ta = double(b.a_voxels), tb = double(b.truth.data.size()) - ta;
      INFO(to_string(m) << " offset " << offset << ": class a " << a << " truth " << ta << ", class b " << bb << " truth " << tb
                        << "; rounds " << r.report.volume_rounds << ", centroids " << r.report.centroids[0] << " "
                        << r.report.centroids[1] << ", noise " << r.report.noise_sigma * (r.report.intensity_hi - r.report.intensity_lo));
      CHECK(std::abs(a - ta) <= 0.01 * ta);
      CHECK(std::abs(bb - tb) <= 0.01 * tb);
      REQUIRE(r.report.pv_volumes_mm3.size() == 2);
      // The estimate itself sits at +1.5-1.6% of the truth on the 28/72 split (the histogram EM moves by
      // 0.1% with the 16-bit intensity codes); the labels' volumes above are the contract.
      CHECK(r.report.pv_volumes_mm3[0] == Approx(ta).epsilon(0.02));
      CHECK(r.report.class_volumes_mm3[0] == Approx(a));
    }
  }
}

TEST_CASE("thin blurred layers keep their partial-volume volume, which a midpoint threshold loses", "[segment][pv]") {
  // Class a is a slab 10 voxels thick (its pure intensity) and four layers 1 voxel thick, 8 voxels apart,
  // blurred by 0.9 voxel: a layer holds less than half class a in every voxel.
  const double nx = 1.0, ny = 0.2534, nz = 0.1181, len = std::sqrt(nx * nx + ny * ny + nz * nz);
  const double centres[] = {7.3, 19.1, 27.2, 35.3, 43.1}, widths[] = {10.0, 1.0, 1.0, 1.0, 1.0};
  auto along = [=](int x, int y, int z) { return (nx * x + ny * y + nz * z) / len; };
  const Blurred b = blurred(
      48, 40.0, 100.0, 2.0, 5,
      [&](int x, int y, int z) {
        double a = 0;
        for (int j = 0; j < 5; ++j) a += phi(along(x, y, z) - centres[j] + widths[j] / 2, 0.9) - phi(along(x, y, z) - centres[j] - widths[j] / 2, 0.9);
        return a;
      },
      [&](int x, int y, int z) {
        for (int j = 0; j < 5; ++j)
          if (std::abs(along(x, y, z) - centres[j]) < widths[j] / 2) return true;
        return false;
      });
  const double ta = double(b.a_voxels);
  const segment::CvtInput in = segment::prepare_cvt_input(b.image, nullptr);
  const double scale = 1.0 / (in.hi - in.lo);
  const std::vector<float> c{float((40.0 - in.lo) * scale), float((100.0 - in.lo) * scale)};
  std::vector<uint8_t> mid(in.f.size());
  double n_mid = 0;
  for (std::size_t i = 0; i < mid.size(); ++i) n_mid += (mid[i] = in.f[i] < 0.5f * (c[0] + c[1]) ? 0 : 1) == 0;
  const segment::PvVolumes v = segment::estimate_pv_volumes(in, in.f, mid, c, 2.0 * scale);
  REQUIRE(v.estimated);
  // Unbounded, the assignment reaches its target (k-means: no edge term holding the layers back); by
  // default (HEWCVT, the shift bounded) the labels move towards it.
  double n_pv[2], target[2];
  for (int k = 0; k < 2; ++k) {
    segment::SegmentParams p = two_classes(true);
    if (k == 1) {
      p.method = segment::SegmentMethod::KMeans;
      p.pv_max_shift = 0.25;
    }
    const segment::SegmentResult r = segment::segment_volume(b.image, nullptr, p);
    n_pv[k] = double(count_label(r.labels, 0));
    target[k] = r.report.pv_volumes_mm3.at(0);
  }
  const double at_default = (n_pv[0] - ta) / ta;
  INFO("class a truth " << ta << ": midpoint " << n_mid << ", partial-volume estimate " << v.voxels[0] << "; HEWCVT labels "
                        << n_pv[0] << " (target " << target[0] << ", default shift), k-means labels " << n_pv[1] << " (target "
                        << target[1] << ", max shift 0.25)");
  CHECK(n_mid < 0.9 * ta);
  CHECK(v.voxels[0] == Approx(ta).epsilon(0.02));
  CHECK(std::abs(n_pv[1] - target[1]) <= 0.0025 * double(b.truth.data.size()));  // the assignment's tolerance
  CHECK(std::abs(target[1] - ta) < std::abs(n_mid - ta));
  CHECK(at_default > (n_mid - ta) / ta);
  CHECK(at_default < 0.03);
}

TEST_CASE("partial-volume volumes of a blurred step leave a masked background out and count the rest", "[segment][pv]") {
  Blurred b = step(40, 20.37, 4.0, 2);
  // A zero background slab: the darkest class, at the minimum intensity.
  for (int z = 0; z < 40; ++z)
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 40; ++x)
        if (y < 6) b.image.at(x, y, z) = 0.0f;
  const segment::CvtInput in = segment::prepare_cvt_input(b.image, nullptr);
  std::vector<uint8_t> labels(in.f.size());
  int64_t ta = 0, bg = 0;
  for (int z = 0; z < 40; ++z)
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 40; ++x) {
        const std::size_t i = std::size_t(x + 40 * (y + 40 * z));
        labels[i] = y < 6 ? 0 : b.truth.data[i] == 0 ? 1 : 2;
        ta += labels[i] == 1;
        bg += labels[i] == 0;
      }
  const float s = static_cast<float>(1.0 / (in.hi - in.lo));
  const std::vector<float> c{0.0f, (40.0f - float(in.lo)) * s, (100.0f - float(in.lo)) * s};
  const segment::PvVolumes v = segment::estimate_pv_volumes(in, in.f, labels, c, 4.0 * s);
  REQUIRE(v.estimated);
  CHECK(v.background == 0);
  CHECK(v.voxels[0] == double(bg));
  CHECK(v.chain_voxels == int64_t(in.f.size()) - bg);
  CHECK(v.voxels[1] == Approx(double(ta)).epsilon(0.02));
  CHECK(v.voxels[1] + v.voxels[2] == Approx(double(v.chain_voxels)));
  CHECK(v.pure[1] == Approx(c[1]).margin(0.02));
  CHECK(v.pure[2] == Approx(c[2]).margin(0.02));
  // No noise estimate: nothing estimated, the counts stay.
  CHECK_FALSE(segment::estimate_pv_volumes(in, in.f, labels, c, 0.0).estimated);
}

TEST_CASE("the volume rounds end at the tolerance, at the shift bound once the count stops moving, or at the round cap", "[segment][pv]") {
  // A blurred step, the targets its partial-volume volumes; the sweep is the nearest generator with the
  // offsets β (no edge term), so that a sweep at unchanged offsets changes nothing.
  const Blurred b = step(40, 21.37, 4.0, 3);
  const segment::CvtInput in = segment::prepare_cvt_input(b.image, nullptr);
  const double scale = 1.0 / (in.hi - in.lo);
  const std::vector<float> c{float((40.0 - in.lo) * scale), float((100.0 - in.lo) * scale)};
  std::vector<uint8_t> labels(in.f.size());
  auto assign = [&](std::span<const float> beta) {
    for (std::size_t i = 0; i < labels.size(); ++i) {
      const double f = in.f[i], d0 = (f - c[0]) * (f - c[0]) + beta[0], d1 = (f - c[1]) * (f - c[1]) + beta[1];
      labels[i] = d1 < d0 ? 1 : 0;
    }
  };
  const std::vector<float> zero(2, 0.0f);
  assign(zero);
  // Biased targets: 1.5% of the voxels more of class a than the midpoint gives, reachable with a shift of
  // 0.45 of the generators' gap, not with one of 0.002.
  segment::PvVolumes t;
  t.estimated = true;
  t.chain_voxels = int64_t(labels.size());
  double na = 0;
  for (uint8_t l : labels) na += l == 0;
  t.voxels = {na + 0.015 * double(labels.size()), double(labels.size()) - na - 0.015 * double(labels.size())};
  int sweeps = 0;
  auto sweep = [&](std::span<const float> beta) {
    ++sweeps;
    assign(beta);
    return std::span<const uint8_t>(labels);
  };
  auto run = [&](double max_shift, double stall) {
    assign(zero);
    sweeps = 0;
    segment::VolumeAssignmentParams p;
    p.max_shift = max_shift;
    p.stall = stall;
    return segment::assign_to_volumes(in, in.f, c, t, labels, sweep, p);
  };
  const segment::VolumeAssignment reach = run(0.45, 0.25);
  INFO("reachable: rounds " << reach.rounds << ", gap " << reach.max_gap << ", stop " << reach.stop);
  CHECK(std::string(reach.stop) == "tolerance");
  CHECK(reach.max_gap <= 2e-3);
  CHECK(reach.rounds < 12);
  // Out of reach: the shift sits at its bound from the first round; a sweep at the bound moves the count by
  // less than a quarter of the tolerance, a sweep after it by nothing.
  const segment::VolumeAssignment bound = run(0.002, 0.25);
  INFO("bounded: rounds " << bound.rounds << ", gap " << bound.max_gap << ", stop " << bound.stop);
  CHECK(std::string(bound.stop) == "bound");
  CHECK(bound.rounds >= 1);
  CHECK(bound.rounds <= 2);
  CHECK(sweeps == bound.rounds);
  CHECK(bound.max_gap > 0.01);
  // With the bound stop turned off the rounds run to the cap, and end with the same labels.
  const std::vector<uint8_t> at_bound = labels;
  const segment::VolumeAssignment capped = run(0.002, 0.0);
  CHECK(std::string(capped.stop) == "rounds");
  CHECK(capped.rounds == 12);
  CHECK(capped.offsets == bound.offsets);
  CHECK(labels == at_bound);
}
