// SA (eq. 12), boundary recall (eq. 13), Dice, confusion and SCV (eq. 14) on hand-made label volumes.
#include <catch2/catch.hpp>
#include <hewmesh/segment/segmentation_metrics.h>

#include <array>
#include <cmath>

using namespace hewmesh;

namespace {
// Two halves split at x = cut (label 0 left, 1 right) on a 20×10×10 grid.
LabelVolume halves(int cut) {
  LabelVolume v(Grid::axis_aligned({20, 10, 10}, {1, 1, 1}));
  for (int z = 0; z < 10; ++z)
    for (int y = 0; y < 10; ++y)
      for (int x = 0; x < 20; ++x) v.at(x, y, z) = x >= cut ? 1 : 0;
  return v;
}
}  // namespace

TEST_CASE("SA, Dice and the confusion matrix count a boundary shifted by 2 voxels exactly", "[segment][metrics]") {
  LabelVolume truth = halves(10), seg = halves(12);  // seg calls x = 10, 11 background
  segment::SegmentationScores s = segment::evaluate_segmentation(seg, truth, nullptr, 2);
  CHECK(s.evaluated == 2000);
  CHECK(s.confusion_at(1, 0) == 200);
  CHECK(s.confusion_at(0, 1) == 0);
  CHECK(s.sa == Approx(90.0));
  CHECK(s.dice[0] == Approx(2.0 * 1000 / (1000 + 1200)));
  CHECK(s.dice[1] == Approx(2.0 * 800 / (1000 + 800)));
}

TEST_CASE("boundary recall counts truth boundary voxels with a segmentation boundary within 2 voxels", "[segment][metrics]") {
  LabelVolume truth = halves(10);
  CHECK(segment::evaluate_segmentation(halves(10), truth, nullptr, 2).br == Approx(100.0));
  // Boundary voxels of truth: x = 9, 10. seg cut at 12: boundary x = 11, 12 → x=10 within 1..2, x=9 within 2.
  CHECK(segment::evaluate_segmentation(halves(12), truth, nullptr, 2).br == Approx(100.0));
  // Cut at 13: seg boundary at x = 12, 13: truth x = 10 hits (distance 2), x = 9 misses (3).
  CHECK(segment::evaluate_segmentation(halves(13), truth, nullptr, 2).br == Approx(50.0));
  CHECK(segment::evaluate_segmentation(halves(15), truth, nullptr, 2).br == Approx(0.0));
}

TEST_CASE("an evaluation region restricts SA to its voxels", "[segment][metrics]") {
  LabelVolume truth = halves(10), seg = halves(12);
  LabelVolume region = halves(10);  // evaluate the truth-1 half only
  segment::SegmentationScores s = segment::evaluate_segmentation(seg, truth, &region, 2);
  CHECK(s.evaluated == 1000);
  CHECK(s.sa == Approx(80.0));
}

TEST_CASE("SCV is the population standard deviation over the mean, in percent", "[segment][metrics]") {
  std::array<double, 4> e{98, 102, 98, 102};
  CHECK(segment::segmentation_coefficient_of_variation(e) == Approx(2.0));
  std::array<double, 3> same{5, 5, 5};
  CHECK(segment::segmentation_coefficient_of_variation(same) == 0.0);
}

TEST_CASE("without a class count the confusion matrix covers only the labels present, up to 65535", "[segment][metrics]") {
  LabelVolume seg(Grid::axis_aligned({4, 1, 1}, {1, 1, 1})), truth = seg;
  seg.data = {0, 65535, 65535, 7};
  truth.data = {0, 65535, 7, 7};
  const segment::SegmentationScores s = segment::evaluate_segmentation(seg, truth, nullptr, 0);
  CHECK(s.classes == 3);
  CHECK(s.labels == std::vector<uint16_t>{0, 7, 65535});
  CHECK(s.confusion.size() == 9);
  CHECK(s.confusion_at(1, 2) == 1);  // truth 7 segmented as 65535
  CHECK(s.sa == Approx(75.0));
  CHECK(s.dice[2] == Approx(2.0 / 3.0));
}
