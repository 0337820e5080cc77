// CVT-based 3D image segmentation: HEWCVT-3D (the paper's section 2, eqs. 1–2) with the k-means and
// EWCVT-3D (Wang et al. 2009) baselines, an optional mask, joint multiplicative bias-field estimation
// (bias_field.h) and the merging of small isolated segments (step 4, merge_segments.h). segment_volume is
// the CPU reference; gpu::segment_volume_gpu (host/…/segment_gpu.h) runs the same loop (cvt_loop.h) with
// the same params and results on a Vulkan device. The method, with the paper's equations, is described in
// docs/method/segmentation.md.
//
// Conventions (the paper leaves them implicit):
//  * Intensities of the clustered voxels are scaled to [0, 1] by their min and max (cvt_input.h); λ and the
//    energies are in those units, centroids are reported in the image's units.
//  * n̂_k(i) is the fraction of the in-region ω-ring neighbours of i whose label is not k (0 when a voxel
//    has no neighbour), so λ does not depend on ω: dist²(f_i, c_k) = (f_i − c_k)² + 2 λ n̂_k(i) (eq. 1,
//    cvt_assign.h).
//  * Energies: k-means Σ_i (f_i − c_{l(i)})²; EWCVT Σ_i dist²(f_i, c_{l(i)}); HEWCVT eq. (2),
//    Σ_i L / Σ_k dist⁻²(f_i, c_k); centroid updates in cvt_update.h.
//  * Iteration t: fit the bias field to U_t (if on), record E(C_t; U_t) and update C; stop when the energy
//    converged (cvt_convergence.h) or after max_iterations; otherwise reassign every voxel by eq. (1) with
//    the counts of U_t (a Jacobi sweep) and update the counts.
//  * Output labels are sorted by centroid: 0 is the darkest cluster. With a mask, voxels outside are 0 and
//    clusters are 1..L (darkest = 1), so that 0 always means "outside".
#pragma once
#include <hewmesh/segment/bias_selection.h>
#include <hewmesh/volume.h>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace hewmesh::segment {

enum class SegmentMethod { KMeans, EWCVT, HEWCVT };
const char* to_string(SegmentMethod m) noexcept;
SegmentMethod parse_segment_method(const std::string& s);  // "kmeans" | "ewcvt" | "hewcvt"

// Histogram (the default, deterministic): the globally optimal 1D k-means of a 256-bin intensity histogram
// (multi-level Otsu, by dynamic programming); it does not fall into the local minima that quantiles give
// when one class (background) holds most voxels. Quantile (deterministic): if one intensity holds more
// than 1/L of the clustered voxels (a masked background, CT air) it seeds cluster 0 and the others are
// the (k + ½)/(L − 1) quantiles of the remaining voxels; otherwise the (k + ½)/L quantiles. Random: the
// intensities of L random clustered voxels with distinct intensities, from `seed` (the paper's choice).
enum class SegmentInit { Histogram, Quantile, Random };
const char* to_string(SegmentInit i) noexcept;
SegmentInit parse_segment_init(const std::string& s);  // "histogram" | "quantile" | "random"

// Per-iteration progress, for a caller that prints it.
struct SegmentIteration {
  int iteration = 0;
  double energy = 0;
  double relative_change = 0;  // |E_t − E_{t−1}| / E_{t−1}; 0 at the first iteration
  int64_t changed = 0;         // voxels whose label changed in this iteration's reassignment
  double seconds = 0;
  // The partition after this iteration as output labels (sorted by centroid, before the volume-unbiased
  // assignment and the merging), made on demand (the GPU path downloads it); valid only during the
  // progress call.
  std::function<LabelVolume()> snapshot;
};

struct SegmentParams {
  SegmentMethod method = SegmentMethod::HEWCVT;
  int classes = 4;                 // L, in [2, 255]
  std::optional<double> lambda;    // ≥ 0, [0,1]² intensity units; unset: default_lambda(method) or a noise rule
  // Unset λ with lambda_noise_scale > 0: λ = lambda_noise_scale · σ̂², σ̂ the image's noise (estimate_noise_sigma
  // in edge_lambda.h, [0,1] units). The edge term then keeps its weight relative to (f − c)², which scales
  // with σ², as the Potts prior does in a Gaussian MRF (λ plays σ²·β). ≥ 0; 0: off.
  double lambda_noise_scale = 0;
  // HEWCVT with the bias field not forced on (off, or bias_select), λ unset and lambda_noise_scale = 0:
  // λ = max(default_lambda(HEWCVT), lambda_noise_scale_no_bias · σ̂²): a stronger edge term on noisy
  // images, never below the default. ≥ 0; 0: the fixed default.
  double lambda_noise_scale_no_bias = 8;
  int omega = 1;                   // ω-ring radius in voxels, [1, 10] (the paper uses 3)
  SegmentInit init = SegmentInit::Histogram;
  uint64_t seed = 1;               // for SegmentInit::Random
  // SegmentInit::Random with the bias field on, or HEWCVT with interior centroids: converge this many
  // seeded random starts by 1D k-means on the histogram and keep the lowest-energy one (random_start in
  // initial_centroids.h); [1, 1000]. The bias off with interior_centroids = false: the paper's raw start.
  int random_candidates = 16;
  int max_iterations = 50;         // ≥ 1
  double tolerance = 1e-4;         // ε on the relative energy change, ≥ 0
  bool bias = true;                // joint bias-field estimation (see bias_field.h); false = the paper
  // With bias: true (`--bias auto`) fits the field only as far as the data support it: at every refit the
  // degree, 0 (none) … bias_max_degree, is chosen by held-out, cross-class model selection
  // (select_bias_field, bias_selection.h); false (`--bias on`) always fits it (fit_bias_field with
  // bias_degree and bias_strong_degree).
  bool bias_select = true;
  int bias_max_degree = 5;         // with bias_select: the highest candidate degree, [1, 7]
  // With bias_select: the first refits choose the degree by the spatial held-out score alone (a trial
  // field), so that a strong field has corrected the labels before the cross-class test judges it on them
  // (on labels made without it, each class is cut out of the intensity range it would have under the
  // field, and the classes disagree). The run does not stop before the first cross-class selection
  // (unless the refits end first). ≥ 0.
  int bias_trial_refits = 4;
  int bias_degree = 3;             // total degree of the log-bias polynomial, [1, 7]
  // Strong fields (BiasFieldParams::strong_degree): this degree once a refined fit's log b spreads more than
  // bias_strong_log_sd; a value ≤ bias_degree keeps bias_degree throughout. [0, 7].
  int bias_strong_degree = 5;
  double bias_strong_log_sd = 0.05;  // ≥ 0, in log intensity
  int bias_iterations = 30;        // ≥ 0: refit the field during the first iterations only, then keep it
  // Beyond the paper (HEWCVT only, with the bias field on or off): the centroid update sums over interior
  // voxels only, those whose ω-ring neighbours all share their label. Boundary voxels are partial volume
  // and pull thin classes' centroids towards their neighbours'; they still count in the energy and are
  // still assigned. false: every voxel, the paper's update (the paper exactly is bias = false,
  // interior_centroids = false and a fixed λ).
  bool interior_centroids = true;
  // Beyond the paper: after the iteration, the boundary between each two classes adjacent in intensity is
  // moved so that every class holds its expected volume under partial volume (volume_assignment.h, with the
  // volumes of pv_volumes.h); the generators and the edge term stay. false: the paper's assignment.
  bool pv_volumes = true;
  // The largest threshold shift of the volume-unbiased assignment, as a fraction of the gap between the
  // two generators (VolumeAssignmentParams::max_shift), in [0, 0.5].
  double pv_max_shift = 0.035;
  // Beyond the paper: before the iteration, smooth the intensities just enough to bring the noise-to-
  // contrast ratio down to this target (choose_noise_filter and filter_intensities in noise_filter.h);
  // an image below it is not changed. ≥ 0; 0: off (the paper).
  double noise_filter_target = 0.14;
  bool merge = true;               // step (4)
  int64_t min_segment_voxels = 0;  // ≥ 0: merge components smaller than this; 0: default_min_segment(grid)
  int threads = 0;                 // CPU threads; 0 = all hardware threads
  std::function<void(const SegmentIteration&)> progress;  // called after each iteration (may be empty)
};

// The fixed λ of each method ([0,1]² intensity units): HEWCVT 0.015, EWCVT 0.01, k-means 0 (unused). HEWCVT
// with the bias field off raises it with the noise (SegmentParams::lambda_noise_scale_no_bias).
double default_lambda(SegmentMethod m);
// Default merge threshold: components of fewer voxels than max(4, 10 mm³ / voxel volume) are specks.
int64_t default_min_segment(const Grid& g);

struct SegmentReport {
  SegmentMethod method = SegmentMethod::HEWCVT;
  int classes = 0;
  double lambda = 0;                   // the λ used, [0,1]² units (0 for k-means)
  double noise_sigma = 0;              // σ̂ in [0,1] units (0 when not estimated; after the noise filter)
  // The noise filter (noise_filter.h): the noise-to-contrast ratio before it (0: not measured) and the
  // tap weight used (0: the intensities were not filtered).
  double noise_to_contrast = 0;
  double noise_filter_weight = 0;
  int omega = 0;
  uint64_t seed = 0;
  std::string init;
  bool bias = false;
  std::string bias_mode = "off";       // "off" | "on" (forced) | "auto" (selected by the data)
  int iterations = 0;
  bool converged = false;
  std::vector<double> energy_history;  // E_t, one per iteration, [0,1]² intensity units
  std::vector<int64_t> changed_history;  // voxels changed by each iteration's reassignment (0 at the last)
  double final_energy = 0;             // the last E_t (the "minimised energy" of eq. 14)
  std::vector<double> centroids;       // sorted ascending, in image intensity units (bias-corrected)
  std::vector<int64_t> class_voxels;   // voxels per output cluster after merging, sorted like centroids
  std::vector<double> class_volumes_mm3;  // the same in mm³ (voxels × voxel volume)
  // pv_volumes: each class's expected volume under partial volume (mm³, sorted like centroids; the target
  // of the volume-unbiased assignment), the rounds it took, the voxels it moved and the largest remaining
  // gap between a cumulative target and count (fraction of the tissue voxels).
  std::vector<double> pv_volumes_mm3;
  int volume_rounds = 0;
  int64_t volume_changed_voxels = 0;
  double volume_gap = 0;
  std::string volume_stop;             // why its rounds ended (VolumeAssignment::stop); empty: not run
  int64_t clustered_voxels = 0;
  int64_t merged_segments = 0;
  int64_t merged_voxels = 0;
  int64_t min_segment_voxels = 0;
  double bias_min = 1, bias_max = 1;   // range of the multiplicative field over clustered voxels
  int bias_degree = 0;                 // degree of the last fitted field (0: none fitted)
  bool interior_centroids = false;     // the centroid update used interior voxels only
  double bias_log_sd = 0;              // its weighted SD of log b over the fitted voxels
  // bias_mode "auto": the degree chosen at each refit (0: no field), and the last selection's scores per
  // candidate degree, the classes it could compare and why it chose what it chose (bias_selection.h).
  std::vector<int> bias_degree_history;
  std::vector<BiasCandidate> bias_candidates;
  int bias_classes_scored = 0;
  std::string bias_reason;
  double intensity_lo = 0, intensity_hi = 1;  // the [0,1] normalisation
  double seconds = 0;                  // whole segmentation, wall clock
  double seconds_per_iteration = 0;
  double seconds_bias = 0, seconds_merge = 0;  // bias fits and corrections; label sorting and merging
  double seconds_volumes = 0;          // the partial-volume estimate and the volume-unbiased assignment
  double seconds_counts = 0;           // CPU path: building and updating the ω-ring counts
  std::string device = "cpu-reference";
  std::vector<std::pair<std::string, double>> kernel_seconds;  // GPU path: device time per kernel
};

// What the run ends with beyond its labels, in the units and class order of the iteration (not sorted):
// the generators, the volume-unbiased offsets and the bias field, for a frozen re-run of blocks of a
// larger volume (frozen_segmentation.h).
struct SegmentFinalState {
  std::vector<float> centroids;  // L generators, [0, 1] units
  std::vector<float> offsets;    // L offsets β of the last volume sweep (empty: pv_volumes off or none)
  BiasField field;               // the last field (unfitted: b ≡ 1), Legendre over the image's own grid
  double g_max = 1;              // the range of g's codes (1: g is f)
};

struct SegmentResult {
  LabelVolume labels;
  SegmentReport report;
  SegmentFinalState final_state;
};

// Segments `image` (nx × ny × nz finite values, any units). mask: optional, the same dimensions, non-zero =
// clustered. Returns the labels on the image's grid (0..L−1, or 0 outside and 1..L with a mask) and the
// report. Throws Error(InvalidInput) for a parameter outside its range (validate_segment_params in
// cvt_input.h: L ∉ [2,255], λ < 0, ω ∉ [1,10], …), an empty image, a mask of other dimensions, an empty
// mask, constant clustered intensities, NaN/Inf voxels, or a random start that finds fewer than L distinct
// intensities.
SegmentResult segment_volume(const Volume& image, const LabelVolume* mask, const SegmentParams& params);
// The same, taking the image over: its data is freed (image left empty) once the scaled intensities are
// made, before the first iteration, so that the caller's copy does not stay alive beside the
// segmentation's. The result is that of the overload above.
SegmentResult segment_volume(Volume&& image, const LabelVolume* mask, const SegmentParams& params);

}  // namespace hewmesh::segment
