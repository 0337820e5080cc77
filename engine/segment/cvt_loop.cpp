#include <hewmesh/segment/bias_field.h>
#include <hewmesh/segment/cvt_assign.h>
#include <hewmesh/segment/cvt_convergence.h>
#include <hewmesh/segment/cvt_loop.h>
#include <hewmesh/segment/edge_lambda.h>
#include <hewmesh/segment/finish_segmentation.h>
#include <hewmesh/segment/initial_centroids.h>
#include <hewmesh/segment/ring_counts.h>

#include <limits>

#include "../core/parallel.h"

namespace hewmesh::segment {

CvtStart start_segmentation(const Volume& image, const LabelVolume* mask, const SegmentParams& p) {
  CvtStart s;
  validate_segment_params(p);
  s.input = prepare_cvt_input(image, mask);
  s.threads = core::detail::resolve_threads(p.threads);
  s.centroids = initial_centroids(s.input, p);
  SegmentReport& r = s.report;
  s.lambda = resolve_lambda(p, s.input, r);
  s.edge_table = edge_weight_table(s.lambda, static_cast<int>(ring_offsets(p.omega).size()));
  r.method = p.method;
  r.classes = p.classes;
  r.lambda = p.method == SegmentMethod::KMeans ? 0.0 : s.lambda;
  r.omega = p.omega;
  r.seed = p.seed;
  r.init = to_string(p.init);
  r.bias = p.bias;
  r.interior_centroids = interior_centroids(p);
  r.clustered_voxels = s.input.clustered;
  r.intensity_lo = s.input.lo;
  r.intensity_hi = s.input.hi;
  return s;
}

namespace {

// The joint bias field of the loop: refitted to the current partition while t ≤ p.bias_iterations; g
// holds the corrected intensities handed to the steps.
struct BiasRefit {
  BiasFieldParams params;
  BiasField field;
  std::vector<float> g;

  BiasRefit(const SegmentParams& p, int threads) {
    params.degree = p.bias_degree;
    params.strong_degree = p.bias_strong_degree;
    params.strong_log_sd = p.bias_strong_log_sd;
    params.threads = threads;
  }

  void refit(const CvtInput& in, std::span<const float> centroids, const CvtSteps& steps, SegmentReport& r) {
    const core::Stopwatch t;
    field = fit_bias_field(in.grid, in.f, in.inside, steps.labels(), centroids, field, params);
    g.resize(in.f.size());
    correct_bias(in.grid, field, in.f, in.inside, g, &r.bias_min, &r.bias_max, params.threads);
    steps.set_intensities(g);
    r.seconds_bias += t.seconds();
    r.bias_degree = field.fitted() ? field.degree : 0;
    r.bias_log_sd = field.log_sd;
  }
};

// Step 3's test at iteration t, E_t the last of r.energy_history (see cvt_convergence.h).
bool converged(const SegmentParams& p, int t, double previous, const SegmentReport& r, int64_t clustered,
               double* relative_change) {
  const double energy = r.energy_history.back();
  const bool flat = energy_converged(previous, energy, p.tolerance, relative_change) ||
                    energy_cycle_converged(r.energy_history, p.tolerance);
  return flat && !bias_still_moving(p, t, r.changed_history, clustered);
}

}  // namespace

SegmentResult run_segmentation(CvtStart& start, const SegmentParams& p, const CvtSteps& steps) {
  const CvtInput& in = start.input;
  SegmentReport& r = start.report;
  std::vector<float> c = start.centroids;
  steps.assign_initial(c);
  BiasRefit bias(p, start.threads);
  double previous = std::numeric_limits<double>::quiet_NaN();
  for (int it = 1; it <= p.max_iterations; ++it) {
    const core::Stopwatch t_it;
    if (p.bias && it <= p.bias_iterations) bias.refit(in, c, steps, r);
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
    if (!done && it < p.max_iterations) info.changed = steps.reassign(c);
    r.changed_history.push_back(info.changed);
    info.seconds = t_it.seconds();
    info.snapshot = [&] { return preview_labels(in, steps.labels(), c); };
    if (p.progress) p.progress(info);
    if (done) break;
  }
  r.final_energy = r.energy_history.empty() ? 0.0 : r.energy_history.back();
  const std::span<const uint8_t> last = steps.labels();
  std::vector<uint8_t> labels(last.begin(), last.end());
  SegmentResult result;
  const core::Stopwatch t_merge;
  result.labels = finish_segmentation(in, labels, c, p, r);
  r.seconds_merge = t_merge.seconds();
  if (steps.report) steps.report(r);
  r.seconds = start.clock.seconds();
  r.seconds_per_iteration = r.iterations ? r.seconds / r.iterations : 0.0;
  result.report = std::move(r);
  return result;
}

}  // namespace hewmesh::segment
