// The head CT's layers (head_layers_ct): the partial-volume rind where the cortex meets a thin CSF takes
// white matter's HU (CSF < WM < GM in CT) and so its class; step 4 gives it back to CSF and grey matter
// without touching the white matter that lies deeper.
#include <catch2/catch.hpp>
#include <hewmesh/error.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/segment/head_ct.h>
#include <hewmesh/segment/head_distance.h>
#include <hewmesh/segment/head_mask.h>
#include <hewmesh/segment/head_tissues.h>

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "test_support.h"

using namespace hewmesh;
using namespace hewmesh::segment;

namespace {

struct BallHead {
  Volume image;
  LabelVolume truth;
  Mask head;
};

// Concentric balls at 1 mm voxels: a ventricle of CSF r < 8 mm, WM to 17.5, GM to 20.5 (3 mm of cortex)
// cut by three 1 mm slits of CSF (sulci), CSF to 22 (1.5 mm, a real head's subarachnoid space), skull to
// 26, scalp to 29, air outside; HU 8 (CSF), 28 (WM), 40 (GM, scalp), 1100, −1000; blurred by 1.5 mm (a
// scanner's point spread and slice), noise of 3 HU.
BallHead ball_head() {
  const Grid g = Grid::axis_aligned({64, 64, 64}, {1, 1, 1});
  BallHead b{Volume(g), LabelVolume(g), Mask(g.voxel_count(), 0)};
  for (int64_t k = 0; k < 64; ++k)
    for (int64_t j = 0; j < 64; ++j)
      for (int64_t i = 0; i < 64; ++i) {
        const double r = std::sqrt((i - 31.5) * (i - 31.5) + (j - 31.5) * (j - 31.5) + (k - 31.5) * (k - 31.5));
        uint16_t l = r < 8 ? kHeadCsf : r < 17.5 ? kHeadWm : r < 20.5 ? kHeadGm : r < 22 ? kHeadCsf : r < 26 ? kHeadSkull : r < 29 ? kHeadScalp : kHeadBackground;
        static constexpr double kHu[8] = {-1000, 40, 1100, 8, 40, 28, 10, -900};
        if (l == kHeadGm && (i == 31 || j == 31 || k == 31)) l = kHeadCsf;  // sulci: 1 mm slits of CSF
        b.truth.at(i, j, k) = l;
        b.image.at(i, j, k) = static_cast<float>(kHu[l]);
        b.head[static_cast<std::size_t>(g.index(i, j, k))] = l != kHeadBackground;
      }
  b.image = smooth_gaussian(b.image, 1.5);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 3.0);
  for (float& v : b.image.data) v = static_cast<float>(v + noise(rng));
  return b;
}

struct Counts {
  int64_t false_wm = 0, true_wm = 0;
};

Counts wm_counts(const LabelVolume& labels, const LabelVolume& truth) {
  Counts c;
  for (std::size_t i = 0; i < labels.data.size(); ++i)
    if (labels.data[i] == kHeadWm) ++(truth.data[i] == kHeadWm ? c.true_wm : c.false_wm);
  return c;
}

}  // namespace

TEST_CASE("head CT: the partial-volume rind between a thin CSF and the cortex is not white matter", "[segment][head]") {
  const BallHead b = ball_head();
  SegmentParams s;
  s.threads = 2;
  HeadCtParams off;
  off.wm_min_depth_mm = 0;
  Mask head0 = b.head, head1 = b.head;
  HeadCtReport r0, r1;
  const HeadLayers without = head_layers_ct(b.image, head0, off, s, r0);
  const HeadLayers with = head_layers_ct(b.image, head1, HeadCtParams{}, s, r1);
  const Counts c0 = wm_counts(without.labels, b.truth), c1 = wm_counts(with.labels, b.truth);
  INFO("WM labels on other tissues: " << c0.false_wm << " without step 4, " << c1.false_wm << " with it ("
                                      << r1.rind_to_csf << " to CSF, " << r1.rind_to_gm << " to GM); on WM: "
                                      << c0.true_wm << ", " << c1.true_wm);
  CHECK(r0.rind_to_csf + r0.rind_to_gm == 0);
  CHECK(r1.rind_to_gm > 0);
  // The sulci's mixed voxels take the WM class without the step (278 when this was written); with it a
  // third fewer (175), the rest deeper than wm_min_depth_mm; the white matter keeps 99% of its voxels.
  CHECK(c0.false_wm > 150);
  CHECK(c1.false_wm < 0.75 * static_cast<double>(c0.false_wm));
  CHECK(c1.true_wm > 0.99 * static_cast<double>(c0.true_wm));
}

TEST_CASE("head CT: a negative white-matter depth is refused", "[segment][head]") {
  const BallHead b = ball_head();
  HeadCtParams p;
  p.wm_min_depth_mm = -1;
  Mask head = b.head;
  HeadCtReport r;
  CHECK_THROWS_AS(head_layers_ct(b.image, head, p, SegmentParams{}, r), Error);
}

TEST_CASE("head CT: on the shared head CT no white matter lies within wm_min_depth_mm of the inner table",
          "[segment][head][shared]") {
  const auto f = test::shared_data_file("ct_invesalius_cranium/cranium_ct_256x256x108_int16le.raw.gz");
  if (f.empty()) HEWMESH_SKIP("../shared/data/ct_invesalius_cranium absent");
  io::ReadOptions o;
  o.raw.dims = std::array<int64_t, 3>{256, 256, 108};
  o.raw.spacing = {0.9570312, 0.9570312, 1.5};
  io::parse_raw_type("int16le", o.raw);
  const Volume image = io::read_volume(f, o);
  HeadMaskResult m = head_mask(image, HeadMaskParams{});
  SegmentParams s;
  s.threads = 2;
  HeadCtReport r;
  const HeadCtParams p;
  const HeadLayers l = head_layers_ct(image, m.mask, p, s, r);
  // The mixed voxels of the cortex and the CSF next to the skull (23 mL within 3 mm of it, 52 mL within
  // 4 mm before the step, when this was written): several mL on a real head.
  const double ml = image.grid.spacing[0] * image.grid.spacing[1] * image.grid.spacing[2] / 1000;
  INFO("rind: " << r.rind_to_csf << " voxels to CSF, " << r.rind_to_gm << " to GM");
  CHECK(static_cast<double>(r.rind_to_csf + r.rind_to_gm) * ml > 10);
  Mask outside(l.labels.data.size());
  for (std::size_t i = 0; i < outside.size(); ++i) {
    const uint16_t v = l.labels.data[i];
    outside[i] = v != kHeadCsf && v != kHeadGm && v != kHeadWm;
  }
  const std::vector<float> d2 = squared_distance_to(image.grid, outside);
  int64_t shallow = 0, wm = 0;
  for (std::size_t i = 0; i < d2.size(); ++i)
    if (l.labels.data[i] == kHeadWm) {
      ++wm;
      shallow += d2[i] < p.wm_min_depth_mm * p.wm_min_depth_mm;
    }
  CHECK(wm > 0);
  CHECK(shallow == 0);
}
