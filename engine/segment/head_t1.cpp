#include <hewmesh/core/stopwatch.h>
#include <hewmesh/error.h>
#include <hewmesh/segment/head_components.h>
#include <hewmesh/segment/head_t1.h>
#include <hewmesh/segment/head_tissues.h>

#include <fmt/format.h>

#include <algorithm>
#include <string>

namespace hewmesh::segment {

namespace {

void check_params(const HeadT1Params& p) {
  const auto bad = [](const std::string& what) { fail(ErrorKind::InvalidInput, "head model (T1): " + what); };
  if (p.coarse_classes < 4 || p.coarse_classes > 12) bad(fmt::format("coarse_classes must be in [4, 12], got {}", p.coarse_classes));
  if (p.coarse_iterations < 1) bad(fmt::format("coarse_iterations must be >= 1, got {}", p.coarse_iterations));
  if (!(p.deep_mm > 0)) bad(fmt::format("deep_mm must be > 0, got {}", p.deep_mm));
  if (!(p.brain_erosion_mm >= 0) || !(p.sulcal_closing_mm >= 0) || !(p.csf_reach_mm >= 0))
    bad("brain_erosion_mm, sulcal_closing_mm and csf_reach_mm must be >= 0");
  if (!(p.skull_reach_mm > 0)) bad(fmt::format("skull_reach_mm must be > 0, got {}", p.skull_reach_mm));
  if (!(p.brain_extracted_fraction > 0 && p.brain_extracted_fraction <= 1))
    bad(fmt::format("brain_extracted_fraction must be in (0, 1], got {}", p.brain_extracted_fraction));
}

Mask where(const LabelVolume& l, int lo, int hi) {
  Mask m(l.data.size());
  for (std::size_t i = 0; i < m.size(); ++i) m[i] = l.data[i] >= lo && l.data[i] <= hi;
  return m;
}

Mask both(const Mask& a, const Mask& b) {
  Mask m(a.size());
  for (std::size_t i = 0; i < m.size(); ++i) m[i] = a[i] && b[i];
  return m;
}

Mask either(const Mask& a, const Mask& b) {
  Mask m(a.size());
  for (std::size_t i = 0; i < m.size(); ++i) m[i] = a[i] || b[i];
  return m;
}

int64_t count(const Mask& m) { return static_cast<int64_t>(std::count_if(m.begin(), m.end(), [](uint8_t v) { return v != 0; })); }

// Step 1: HEWCVT with the coarse class count over the head.
LabelVolume coarse_classes(const Volume& image, const Mask& head, const HeadT1Params& p, SegmentParams s, HeadT1Report& r) {
  s.classes = p.coarse_classes;
  s.max_iterations = std::min(s.max_iterations, p.coarse_iterations);
  const LabelVolume m = mask_labels(image.grid, head);
  SegmentResult res = segment_volume(image, &m, s);
  r.coarse_centroids = res.report.centroids;
  r.coarse_iterations = res.report.iterations;
  return std::move(res.labels);
}

// Step 2: GM and WM are the two most frequent classes deep inside the head; dark is class 1.
void class_roles(const Grid& g, const LabelVolume& coarse, const Mask& head, const HeadT1Params& p, HeadT1Report& r) {
  Mask outside(head.size());
  for (std::size_t i = 0; i < head.size(); ++i) outside[i] = !head[i];
  const std::vector<float> d2 = squared_distance_to(g, outside);
  std::vector<int64_t> deep(static_cast<std::size_t>(p.coarse_classes) + 1, 0);
  const auto deep2 = static_cast<float>(p.deep_mm * p.deep_mm);
  for (std::size_t i = 0; i < d2.size(); ++i)
    if (head[i] && d2[i] > deep2) ++deep[coarse.data[i]];
  std::vector<int> order;
  for (int k = 1; k <= p.coarse_classes; ++k) order.push_back(k);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return deep[static_cast<std::size_t>(a)] > deep[static_cast<std::size_t>(b)]; });
  if (deep[static_cast<std::size_t>(order[1])] == 0)
    fail(ErrorKind::InvalidInput, fmt::format("head model (T1): no brain deeper than {} mm inside the head mask (is this a head?)", p.deep_mm));
  r.gm_class = std::min(order[0], order[1]);
  r.wm_class = std::max(order[0], order[1]);
  r.dark_class = 1;
  if (r.gm_class <= r.dark_class)
    fail(ErrorKind::InvalidInput, "head model (T1): the darkest intensity class dominates the inside of the head (is this a T1?)");
}

// Step 3: the largest brain-intensity body once bridges thinner than 2·erosion are cut, holes filled.
Mask brain_body(const Grid& g, const LabelVolume& coarse, const HeadT1Params& p, const HeadT1Report& r) {
  const Mask b0 = where(coarse, r.gm_class, r.wm_class);
  const Mask core = largest_component(g, erode(g, b0, p.brain_erosion_mm));
  return fill_holes(g, both(dilate(g, core, p.brain_erosion_mm + 0.5), b0));
}

// Step 4: the brain's closed envelope plus the fluid within reach of it.
Mask intracranial(const Grid& g, const Mask& brain, const Mask& fluid, const HeadT1Params& p) {
  const Mask envelope = fill_holes_in_slices(g, fill_holes(g, close(g, brain, p.sulcal_closing_mm)));
  const Mask grow = either(envelope, both(fluid, dilate(g, envelope, p.csf_reach_mm)));
  return fill_holes_in_slices(g, components_touching(g, grow, envelope));
}

// Step 5: CSF, GM, WM by HEWCVT inside `region`; 0 elsewhere, 1..3 inside.
LabelVolume brain_tissues(const Volume& image, const Mask& region, SegmentParams s, HeadT1Report& r) {
  s.classes = 3;
  const LabelVolume m = mask_labels(image.grid, region);
  SegmentResult res = segment_volume(image, &m, s);
  r.brain_centroids = res.report.centroids;
  r.brain_iterations = res.report.iterations;
  return std::move(res.labels);
}

// Step 6: the head tissues from the ICV's classes and the dark voxels' distance to the ICV.
HeadLayers assemble(const Grid& g, const Mask& head, const Mask& icv, const LabelVolume& brain3, const LabelVolume& coarse,
                    const HeadT1Params& p, const HeadT1Report& r) {
  HeadLayers out;
  out.labels = LabelVolume(g, kHeadBackground);
  out.fluid.assign(head.size(), 0);
  const std::vector<float> d2 = squared_distance_to(g, icv);
  const auto reach2 = static_cast<float>(p.skull_reach_mm * p.skull_reach_mm);
  static constexpr uint16_t kBrain[4] = {kHeadBackground, kHeadCsf, kHeadGm, kHeadWm};
  for (std::size_t i = 0; i < head.size(); ++i) {
    uint16_t& l = out.labels.data[i];
    const int c = coarse.data[i];
    if (icv[i]) l = kBrain[std::min<int>(3, brain3.data[i])];
    else if (!head[i]) l = kHeadBackground;
    else if (c == r.dark_class) l = d2[i] <= reach2 ? kHeadSkull : kHeadAir;
    else {
      l = kHeadScalp;
      out.fluid[i] = c == r.dark_class + 1 && c < r.gm_class;
    }
    if (icv[i] && l == kHeadBackground) l = kHeadCsf;
  }
  return out;
}

}  // namespace

LabelVolume mask_labels(const Grid& grid, const Mask& mask) {
  LabelVolume m(grid, 0);
  for (std::size_t i = 0; i < mask.size(); ++i) m.data[i] = mask[i] ? 1 : 0;
  return m;
}

HeadLayers head_layers_t1(const Volume& image, const Mask& head, const HeadT1Params& p, const SegmentParams& intensity,
                          HeadT1Report& r) {
  check_params(p);
  const Grid& g = image.grid;
  r.head_voxels = count(head);
  if (r.head_voxels == 0) fail(ErrorKind::InvalidInput, "head model (T1): the head mask is empty");
  core::Stopwatch clock;
  const LabelVolume coarse = coarse_classes(image, head, p, intensity, r);
  r.coarse_seconds = clock.lap();
  class_roles(g, coarse, head, p, r);
  const Mask brain = brain_body(g, coarse, p, r);
  const Mask fluid = where(coarse, r.dark_class + 1, r.gm_class - 1);
  const Mask icv = both(intracranial(g, brain, fluid, p), head);
  r.brain_voxels = count(brain);
  r.icv_voxels = count(icv);
  r.rules_seconds = clock.lap();
  const bool extracted = static_cast<double>(r.icv_voxels) > p.brain_extracted_fraction * static_cast<double>(r.head_voxels);
  const LabelVolume brain3 = brain_tissues(image, extracted ? head : icv, intensity, r);
  r.brain_seconds = clock.lap();
  HeadLayers out = assemble(g, head, extracted ? head : icv, brain3, coarse, p, r);
  out.brain_extracted = extracted;
  if (extracted) std::fill(out.fluid.begin(), out.fluid.end(), 0);
  r.rules_seconds += clock.lap();
  return out;
}

}  // namespace hewmesh::segment
