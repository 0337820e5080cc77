#include <hewmesh/core/stopwatch.h>
#include <hewmesh/error.h>
#include <hewmesh/segment/head_components.h>
#include <hewmesh/segment/head_ct.h>
#include <hewmesh/segment/head_distance.h>
#include <hewmesh/segment/head_enclosure.h>
#include <hewmesh/segment/head_mask.h>
#include <hewmesh/segment/head_tissues.h>

#include <fmt/format.h>

#include <algorithm>

namespace hewmesh::segment {

namespace {

void check_params(const HeadCtParams& p) {
  const auto bad = [](const std::string& what) { fail(ErrorKind::InvalidInput, "head model (CT): " + what); };
  if (!(p.bone_hu > p.air_hu)) bad(fmt::format("bone_hu ({}) must be above air_hu ({})", p.bone_hu, p.air_hu));
  if (p.enclosed_directions < 1 || p.enclosed_directions > 26) bad(fmt::format("enclosed_directions must be in [1, 26], got {}", p.enclosed_directions));
  if (!(p.detach_mm >= 0)) bad("detach_mm must be >= 0");
  if (!(p.wm_min_depth_mm >= 0)) bad("wm_min_depth_mm must be >= 0");
  if (!(p.brain_window_low < p.brain_window_high)) bad("brain_window_low must be below brain_window_high");
  if (!(p.eye_fluid_low < p.eye_fluid_high)) bad("eye_fluid_low must be below eye_fluid_high");
}

int64_t count(const Mask& m) { return static_cast<int64_t>(std::count_if(m.begin(), m.end(), [](uint8_t v) { return v != 0; })); }

// Step 0: the head without what touches it through a neck thinner than 2·detach_mm.
int64_t detach(const Grid& g, Mask& head, double r_mm) {
  if (r_mm <= 0) return 0;
  const Mask body = largest_component(g, erode(g, head, r_mm));
  if (count(body) == 0) return 0;
  const Mask near = dilate(g, body, r_mm + 1);
  int64_t cut = 0;
  for (std::size_t i = 0; i < head.size(); ++i)
    if (head[i] && !near[i]) {
      head[i] = 0;
      ++cut;
    }
  head = largest_component(g, head);
  return cut;
}

// Step 2: the largest body of soft tissue enclosed by bone in at least min_directions of the 26
// directions, holes filled.
Mask intracranial(const Grid& g, const Mask& head, const Mask& bone, const Mask& soft, int min_directions) {
  Mask outside(head.size());
  for (std::size_t i = 0; i < head.size(); ++i) outside[i] = !head[i];
  const std::vector<uint8_t> enclosed = enclosure_counts(g, bone, outside);
  Mask inside(bone.size());
  for (std::size_t i = 0; i < inside.size(); ++i) inside[i] = soft[i] && enclosed[i] >= min_directions;
  const Mask core = largest_component(g, inside);
  if (count(core) == 0) fail(ErrorKind::InvalidInput, "head model (CT): no soft tissue enclosed by bone (is this a head CT?)");
  return fill_holes(g, core);
}

// Step 3: four classes by HEWCVT on the clamped HU inside the ICV (labels 1..4: CSF, WM, GM, dense).
LabelVolume brain_tissues(const Volume& image, const Mask& icv, const HeadCtParams& p, SegmentParams s, HeadCtReport& r) {
  Volume clamped = image;
  for (float& v : clamped.data) v = std::clamp(v, static_cast<float>(p.brain_window_low), static_cast<float>(p.brain_window_high));
  s.classes = 4;
  s.bias = false;
  const LabelVolume m = mask_labels(image.grid, icv);
  SegmentResult res = segment_volume(clamped, &m, s);
  r.brain_centroids = res.report.centroids;
  r.brain_iterations = res.report.iterations;
  return std::move(res.labels);
}

// Step 4: WM voxels within depth_mm of the ICV's border go to CSF or GM by the nearer centroid.
void relabel_rind(const Volume& image, const Mask& icv, double depth_mm, const std::vector<double>& c, HeadLayers& out,
                  HeadCtReport& r) {
  if (!(depth_mm > 0) || c.size() < 3) return;
  Mask outside(icv.size());
  for (std::size_t i = 0; i < icv.size(); ++i) outside[i] = !icv[i];
  const std::vector<float> d2 = squared_distance_to(image.grid, outside);
  const double limit = depth_mm * depth_mm, mid = 0.5 * (c[0] + c[2]);
  for (std::size_t i = 0; i < icv.size(); ++i) {
    uint16_t& l = out.labels.data[i];
    if (l != kHeadWm || !(d2[i] < limit)) continue;
    const bool gm = image.data[i] >= mid;
    l = gm ? kHeadGm : kHeadCsf;
    ++(gm ? r.rind_to_gm : r.rind_to_csf);
  }
}

}  // namespace

HeadLayers head_layers_ct(const Volume& image, Mask& head, const HeadCtParams& p, const SegmentParams& intensity,
                          HeadCtReport& r) {
  check_params(p);
  const Grid& g = image.grid;
  core::Stopwatch clock;
  r.detached_voxels = detach(g, head, p.detach_mm);
  r.head_voxels = count(head);
  Mask bone(head.size()), air(head.size()), soft(head.size());
  for (std::size_t i = 0; i < head.size(); ++i) {
    bone[i] = head[i] && image.data[i] > p.bone_hu;
    air[i] = head[i] && image.data[i] < p.air_hu;
    soft[i] = head[i] && !bone[i] && !air[i];
  }
  const Mask icv = intracranial(g, head, bone, soft, p.enclosed_directions);
  r.bone_voxels = count(bone);
  r.air_voxels = count(air);
  r.icv_voxels = count(icv);
  r.rules_seconds = clock.lap();
  const LabelVolume brain3 = brain_tissues(image, icv, p, intensity, r);
  r.brain_seconds = clock.lap();
  const Volume smooth = smooth_gaussian(image, 1.0);
  HeadLayers out;
  out.labels = LabelVolume(g, kHeadBackground);
  out.fluid.assign(head.size(), 0);
  // In CT grey matter is denser than white; the densest class is partial volume with the inner table of
  // the skull (and vessels, calcifications), where the subarachnoid CSF lies.
  static constexpr uint16_t kBrain[5] = {kHeadCsf, kHeadCsf, kHeadWm, kHeadGm, kHeadCsf};
  for (std::size_t i = 0; i < head.size(); ++i) {
    uint16_t& l = out.labels.data[i];
    if (icv[i]) l = kBrain[std::min<int>(4, brain3.data[i])];
    else if (bone[i]) l = kHeadSkull;
    else if (air[i]) l = kHeadAir;
    else if (soft[i]) {
      l = kHeadScalp;
      out.fluid[i] = smooth.data[i] >= p.eye_fluid_low && smooth.data[i] <= p.eye_fluid_high;
    }
  }
  relabel_rind(image, icv, p.wm_min_depth_mm, r.brain_centroids, out, r);
  r.rules_seconds += clock.lap();
  return out;
}

}  // namespace hewmesh::segment
