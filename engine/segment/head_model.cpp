#include <hewmesh/core/label_volumes.h>
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/error.h>
#include <hewmesh/segment/head_model.h>
#include <hewmesh/segment/head_tissues.h>

#include <fmt/format.h>

#include <algorithm>

namespace hewmesh::segment {

namespace {

HeadLayers layers(const Volume& image, HeadMaskResult& m, const HeadParams& p, HeadReport& r) {
  if (r.modality == HeadModality::CT) return head_layers_ct(image, m.mask, p.ct, p.intensity, r.ct);
  return head_layers_t1(image, m.mask, p.t1, p.intensity, r.t1);
}

std::string brain_extracted_note(const HeadT1Report& t1) {
  return fmt::format(
      "brain-extracted image: the intracranial volume fills {:.0f}% of the head mask, so there is no skull or scalp "
      "in it; labels CSF, GM and WM only",
      100.0 * static_cast<double>(t1.icv_voxels) / static_cast<double>(std::max<int64_t>(1, t1.head_voxels)));
}

}  // namespace

const char* to_string(HeadModality m) noexcept {
  switch (m) {
    case HeadModality::Auto: return "auto";
    case HeadModality::T1: return "t1";
    case HeadModality::CT: return "ct";
  }
  return "?";
}

HeadModality parse_head_modality(const std::string& s) {
  if (s == "auto") return HeadModality::Auto;
  if (s == "t1") return HeadModality::T1;
  if (s == "ct") return HeadModality::CT;
  fail(ErrorKind::InvalidInput, "modality: expected auto, t1 or ct, got '" + s + "'");
}

HeadModality detect_head_modality(const Volume& image, double ct_low_fraction) {
  if (image.data.empty()) return HeadModality::T1;
  int64_t low = 0;
  float mn = image.data.front();
  for (float v : image.data) {
    low += v < -500;
    mn = std::min(mn, v);
  }
  const bool ct = mn <= -900 && static_cast<double>(low) >= ct_low_fraction * static_cast<double>(image.data.size());
  return ct ? HeadModality::CT : HeadModality::T1;
}

std::vector<HeadTissueCount> head_tissue_counts(const LabelVolume& labels) {
  const core::LabelVolumes v = core::label_volumes(labels);
  std::vector<HeadTissueCount> out;
  for (uint16_t l = 0; l < kHeadTissueCount; ++l) out.push_back({l, head_tissue_name(l), v.count(l), v.volume(l) / 1000});
  return out;
}

HeadResult segment_head(const Volume& image, const HeadParams& p) {
  const core::Stopwatch total;
  core::Stopwatch clock;
  HeadResult res;
  HeadReport& r = res.report;
  r.modality_detected = p.modality == HeadModality::Auto;
  r.modality = r.modality_detected ? detect_head_modality(image) : p.modality;
  HeadMaskResult m = head_mask(image, p.mask);
  r.step_seconds.emplace_back("mask", clock.lap());
  HeadLayers l = layers(image, m, p, r);
  res.labels = std::move(l.labels);
  r.brain_extracted = l.brain_extracted;
  r.step_seconds.emplace_back("layers", clock.lap());
  if (r.brain_extracted) r.note = brain_extracted_note(r.t1);
  if (p.eyes && !r.brain_extracted) find_eyes(image.grid, l.fluid, res.labels, p.eye, r.eyes);
  r.step_seconds.emplace_back("eyes", clock.lap());
  HeadTopologyParams tp = p.topology_params;
  tp.allow_openings = p.allow_openings;
  if (p.topology && !r.brain_extracted) {
    r.topology = enforce_head_topology(res.labels, tp);
  } else {
    r.topology.forbidden_before = head_forbidden_face_contacts(res.labels, p.allow_openings);
    r.topology.forbidden_after = r.topology.forbidden_before;
  }
  r.step_seconds.emplace_back("topology", clock.lap());
  r.mask = std::move(m);
  r.mask.mask.clear();
  r.mask.mask.shrink_to_fit();
  r.tissues = head_tissue_counts(res.labels);
  r.seconds = total.seconds();
  return res;
}

}  // namespace hewmesh::segment
