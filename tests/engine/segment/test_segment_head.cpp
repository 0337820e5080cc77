// The head model (segment_head) on a generated head, as a T1 and as a CT: tissues nested (brain inside
// CSF inside a closed skull inside scalp), no forbidden contacts, the eyes and the air cavity found,
// Dice per tissue; bad params refused. (A brain-extracted T1 is tested on a real one by
// tests/cli/test_segment_head.sh.)
#include <catch2/catch.hpp>
#include <hewmesh/core/material_contacts.h>
#include <hewmesh/error.h>
#include <hewmesh/segment/head_model.h>
#include <hewmesh/segment/head_tissues.h>

#include "head_phantom.h"

using namespace hewmesh;
using namespace hewmesh::segment;

namespace {

double dice(const LabelVolume& a, const LabelVolume& b, uint16_t l) {
  int64_t both = 0, na = 0, nb = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) {
    na += a.data[i] == l;
    nb += b.data[i] == l;
    both += a.data[i] == l && b.data[i] == l;
  }
  return na + nb ? 2.0 * double(both) / double(na + nb) : 1.0;
}

void check_topology(const LabelVolume& labels) {
  const auto contacts = core::label_contacts(labels, core::ContactConnectivity::Face);
  const auto rules = head_forbidden_contacts(false);
  CHECK(core::forbidden_contacts(contacts, rules).empty());
  // The brain meets CSF and nothing outside it.
  for (const auto& c : contacts) {
    INFO(c.a << "-" << c.b);
    if (c.a == kHeadGm || c.a == kHeadWm || c.b == kHeadGm || c.b == kHeadWm) {
      const bool inner = (c.a == kHeadCsf || c.a == kHeadGm) && (c.b == kHeadGm || c.b == kHeadWm);
      CHECK(inner);
    }
  }
}

HeadParams quiet() {
  HeadParams p;
  p.intensity.threads = 2;
  return p;
}

}  // namespace

TEST_CASE("segment_head: a T1 head comes out nested, closed and close to the truth", "[segment][head]") {
  const test::HeadPhantom ph = test::make_head_phantom(false, 5.0);
  const HeadResult r = segment_head(ph.image, quiet());
  CHECK(r.report.modality == HeadModality::T1);
  CHECK(r.report.modality_detected);
  CHECK_FALSE(r.report.brain_extracted);
  CHECK(r.report.topology.skull_closed);
  CHECK(r.report.topology.forbidden_after.empty());
  CHECK(r.report.eyes.volume_ml.size() == 2);
  check_topology(r.labels);
  CHECK(dice(r.labels, ph.truth, kHeadScalp) > 0.85);
  CHECK(dice(r.labels, ph.truth, kHeadSkull) > 0.75);
  CHECK(dice(r.labels, ph.truth, kHeadCsf) > 0.6);
  CHECK(dice(r.labels, ph.truth, kHeadGm) > 0.85);
  CHECK(dice(r.labels, ph.truth, kHeadWm) > 0.9);
  CHECK(dice(r.labels, ph.truth, kHeadEyes) > 0.6);
  CHECK(dice(r.labels, ph.truth, kHeadAir) > 0.5);
}

TEST_CASE("segment_head: a head CT by Hounsfield ranges, detected as CT", "[segment][head]") {
  const test::HeadPhantom ph = test::make_head_phantom(true, 6.0);
  const HeadResult r = segment_head(ph.image, quiet());
  CHECK(r.report.modality == HeadModality::CT);
  CHECK(r.report.modality_detected);
  CHECK(r.report.topology.skull_closed);
  CHECK(r.report.topology.forbidden_after.empty());
  check_topology(r.labels);
  CHECK(dice(r.labels, ph.truth, kHeadSkull) > 0.9);
  CHECK(dice(r.labels, ph.truth, kHeadScalp) > 0.85);
  CHECK(dice(r.labels, ph.truth, kHeadAir) > 0.7);
  // The brain as a whole (CT's grey/white contrast is a few HU): CSF, GM and WM inside the skull.
  int64_t both = 0, n_truth = 0, n_out = 0;
  for (std::size_t i = 0; i < ph.truth.data.size(); ++i) {
    const bool t = ph.truth.data[i] >= kHeadCsf && ph.truth.data[i] <= kHeadWm;
    const bool o = r.labels.data[i] >= kHeadCsf && r.labels.data[i] <= kHeadWm;
    n_truth += t;
    n_out += o;
    both += t && o;
  }
  CHECK(2.0 * double(both) / double(n_truth + n_out) > 0.95);
}

TEST_CASE("segment_head: bad params and modality names are refused", "[segment][head]") {
  const test::HeadPhantom ph = test::make_head_phantom(false, 3.0);
  HeadParams p = quiet();
  p.ct.enclosed_directions = 0;
  p.modality = HeadModality::CT;
  CHECK_THROWS_AS(segment_head(ph.image, p), Error);
  CHECK_THROWS_AS(parse_head_modality("pet"), Error);
  CHECK(parse_head_modality("ct") == HeadModality::CT);
  CHECK_THROWS_AS(segment_head(Volume(Grid::axis_aligned({8, 8, 8}, {1, 1, 1})), quiet()), Error);
}
