#include <hewmesh/segment/bias_field.h>
#include <hewmesh/segment/bias_selection.h>
#include <hewmesh/segment/cvt_assign.h>
#include <hewmesh/segment/cvt_convergence.h>
#include <hewmesh/segment/cvt_loop.h>
#include <hewmesh/segment/edge_lambda.h>
#include <hewmesh/segment/finish_segmentation.h>
#include <hewmesh/segment/initial_centroids.h>
#include <hewmesh/segment/noise_filter.h>
#include <hewmesh/segment/pv_volumes.h>
#include <hewmesh/segment/ring_counts.h>
#include <hewmesh/segment/volume_assignment.h>

#include <algorithm>
#include <limits>
#include <numeric>

#include "../core/parallel.h"

namespace hewmesh::segment {

CvtStart start_segmentation(const Volume& image, const LabelVolume* mask, const SegmentParams& p) {
  CvtStart s;
  validate_segment_params(p);
  s.input = prepare_cvt_input(image, mask);
  s.threads = core::detail::resolve_threads(p.threads);
  SegmentReport& r = s.report;
  if (p.noise_filter_target > 0) {
    NoiseFilterParams fp;
    fp.target = p.noise_filter_target;
    const NoiseFilterChoice fc = choose_noise_filter(s.input, p.classes, fp);
    filter_intensities(s.input, fc.weight, s.threads);
    r.noise_to_contrast = fc.noise_to_contrast;
    r.noise_filter_weight = fc.weight;
  }
  s.centroids = initial_centroids(s.input, p);
  s.lambda = resolve_lambda(p, s.input, r);
  s.edge_table = edge_weight_table(s.lambda, static_cast<int>(ring_offsets(p.omega).size()));
  r.method = p.method;
  r.classes = p.classes;
  r.lambda = p.method == SegmentMethod::KMeans ? 0.0 : s.lambda;
  r.omega = p.omega;
  r.seed = p.seed;
  r.init = to_string(p.init);
  r.bias = p.bias;
  r.bias_mode = !p.bias ? "off" : p.bias_select ? "auto" : "on";
  r.interior_centroids = interior_centroids(p);
  r.clustered_voxels = s.input.clustered;
  r.intensity_lo = s.input.lo;
  r.intensity_hi = s.input.hi;
  return s;
}

namespace {

// The bias fits' sampling step: every 2nd voxel along each axis (BiasFieldParams' default), more on
// volumes where that would fit more than kBiasFitVoxels voxels: a field of degree ≤ 7 (at most 120 terms)
// is fixed long before, and on a 1024³ volume the fits' normal equations over 134 M voxels took half the
// segmentation's bias time. Volumes up to 64 M voxels (every shared scan, 384³) keep step 2.
constexpr double kBiasFitVoxels = 8e6;
int bias_fit_subsample(const Grid& g) {
  int s = 2;
  while (double(g.voxel_count()) / (double(s) * s * s) > kBiasFitVoxels) ++s;
  return s;
}

// The joint bias field of the loop: refitted to the current partition while t ≤ p.bias_iterations; g
// holds the corrected intensities handed to the steps (empty while b ≡ 1: then the steps read f).
struct BiasRefit {
  BiasFieldParams params;
  BiasField field;
  Intensities g;

  BiasRefit(const SegmentParams& p, const Grid& grid, int threads) {
    params.subsample = bias_fit_subsample(grid);
    params.degree = p.bias_degree;
    params.strong_degree = p.bias_strong_degree;
    params.strong_log_sd = p.bias_strong_log_sd;
    params.threads = threads;
  }

  void refit(const CvtInput& in, std::span<const float> centroids, const CvtSteps& steps, const SegmentParams& p,
             SegmentReport& r) {
    const core::Stopwatch t;
    if (p.bias_select) {
      BiasSelectionParams sp;
      sp.max_degree = p.bias_max_degree;
      sp.cross_class = static_cast<int>(r.bias_degree_history.size()) >= p.bias_trial_refits;
      BiasSelection s = select_bias_field(in.grid, in.f, in.inside, steps.labels(), centroids, field, params, sp);
      field = std::move(s.field);
      r.bias_degree_history.push_back(s.degree);
      r.bias_candidates = std::move(s.candidates);
      r.bias_classes_scored = s.classes_scored;
      r.bias_reason = std::move(s.reason);
    } else {
      field = fit_bias_field(in.grid, in.f, in.inside, steps.labels(), centroids, field, params);
    }
    g.release();  // before the new store is made: two would be alive at once
    g = correct_bias(in.grid, field, in.f, in.inside, &r.bias_min, &r.bias_max, params.threads);
    steps.set_intensities(current(in));
    r.seconds_bias += t.seconds();
    r.bias_degree = field.fitted() ? field.degree : 0;
    r.bias_log_sd = field.log_sd;
  }

  IntensityView current(const CvtInput& in) const { return g.empty() ? in.f.view() : g.view(); }
};

// Step 3's test at iteration t, E_t the last of r.energy_history (see cvt_convergence.h).
bool converged(const SegmentParams& p, int t, double previous, const SegmentReport& r, int64_t clustered,
               double* relative_change) {
  const double energy = r.energy_history.back();
  const bool flat = energy_converged(previous, energy, p.tolerance, relative_change) ||
                    energy_cycle_converged(r.energy_history, p.tolerance);
  // A field selected away at this refit and the one before it (b ≡ 1 both times) does not move the labels;
  // a trial field is not a decision: the run goes on until a cross-class selection has been made.
  const auto& h = r.bias_degree_history;
  const bool unit_field = p.bias_select && h.size() >= 2 && h.back() == 0 && h[h.size() - 2] == 0;
  const bool in_trial = p.bias_select && p.bias && t < p.bias_iterations && int(h.size()) <= p.bias_trial_refits;
  return flat && !in_trial && (unit_field || !bias_still_moving(p, t, r.changed_history, clustered));
}

// The volume-unbiased assignment of the final partition through the driver's sweeps, on intensities g
// (the steps' current ones), and its report fields (targets sorted by centroid, in mm³).
std::vector<float> unbias_volumes(const CvtInput& in, const SegmentParams& p, const CvtSteps& steps, IntensityView g,
                                  std::span<const float> c, SegmentReport& r) {
  const core::Stopwatch t;
  const std::span<const uint8_t> labels = steps.labels();
  const PvVolumes v = estimate_pv_volumes(in, g, labels, c, r.noise_sigma);
  VolumeAssignmentParams vp;
  vp.max_shift = p.pv_max_shift;
  const VolumeAssignment a = assign_to_volumes(
      in, g, c, v, labels,
      [&](std::span<const float> offsets) {
        steps.reassign(c, offsets);
        return steps.labels();
      },
      vp);
  std::vector<int> order(c.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return c[std::size_t(x)] < c[std::size_t(y)]; });
  r.pv_volumes_mm3.clear();
  for (int k : order) r.pv_volumes_mm3.push_back(v.voxels[std::size_t(k)] * in.grid.voxel_volume());
  r.volume_rounds = a.rounds;
  r.volume_changed_voxels = a.changed;
  r.volume_gap = a.max_gap;
  r.volume_stop = a.stop;
  r.seconds_volumes = t.seconds();
  return a.offsets;
}

}  // namespace

SegmentResult run_segmentation(CvtStart& start, const SegmentParams& p, const CvtSteps& steps) {
  const CvtInput& in = start.input;
  SegmentReport& r = start.report;
  std::vector<float> c = start.centroids;
  steps.assign_initial(c);
  BiasRefit bias(p, in.grid, start.threads);
  double previous = std::numeric_limits<double>::quiet_NaN();
  for (int it = 1; it <= p.max_iterations; ++it) {
    const core::Stopwatch t_it;
    if (p.bias && it <= p.bias_iterations) bias.refit(in, c, steps, p, r);
    const CvtSums s = steps.sums(c);
    c = centroids_from_sums(s, c);
    SegmentIteration info;
    info.iteration = it;
    info.energy = s.energy;
    r.energy_history.push_back(s.energy);
    const bool done = converged(p, it, previous, r, in.clustered, &info.relative_change);
    previous = s.energy;
    r.iterations = it;
    if (done) r.converged = true;
    if (!done && it < p.max_iterations) info.changed = steps.reassign(c, {});
    r.changed_history.push_back(info.changed);
    info.seconds = t_it.seconds();
    info.snapshot = [&] { return preview_labels(in, steps.labels(), c); };
    if (p.progress) p.progress(info);
    if (done) break;
  }
  r.final_energy = r.energy_history.empty() ? 0.0 : r.energy_history.back();
  SegmentResult result;
  result.final_state.centroids = c;
  result.final_state.field = bias.field;
  result.final_state.g_max = bias.g.empty() ? 1.0 : double(bias.g.step()) * Intensities::kMaxCode;
  if (p.pv_volumes) {
    // The volume phase reads g only (and the noise estimate, made here from f if not yet made): a
    // separate g lets f go first, so that the phase's copy of the partition does not raise the peak.
    if (!(r.noise_sigma > 0)) r.noise_sigma = estimate_noise_sigma(in, histogram_centroids(in, p.classes));
    if (!bias.g.empty()) start.input.f.release();
    result.final_state.offsets = unbias_volumes(in, p, steps, bias.current(in), c, r);
  }
  // Only the partition, the flags and the grid are read from here on: free both intensity stores before
  // the partition is copied, and the driver's state after, so that neither the copy nor merging's
  // component ids come on top of them.
  bias.g.release();
  start.input.f.release();
  const std::span<const uint8_t> last = steps.labels();
  std::vector<uint8_t> labels(last.begin(), last.end());
  if (steps.release) steps.release();
  const core::Stopwatch t_merge;
  result.labels = finish_segmentation(in, labels, c, p, r);
  r.seconds_merge = t_merge.seconds();
  r.class_volumes_mm3.clear();
  for (const int64_t n : r.class_voxels) r.class_volumes_mm3.push_back(double(n) * in.grid.voxel_volume());
  if (steps.report) steps.report(r);
  r.seconds = start.clock.seconds();
  r.seconds_per_iteration = r.iterations ? r.seconds / r.iterations : 0.0;
  result.report = std::move(r);
  return result;
}

}  // namespace hewmesh::segment
