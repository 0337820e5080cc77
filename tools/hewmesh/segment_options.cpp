// The options of `hewmesh segment` and their translation to segment::SegmentParams (segment_options.h).
#include "segment_options.h"

#include <hewmesh/gpu/segment_gpu.h>
#include <hewmesh/segment/cvt_input.h>

#include "volume_options.h"

namespace hewmesh::tool {

void add_segment_options(CLI::App* cmd, SegmentOptions& o) {
  cmd->add_option("--classes,-L", o.classes, "number of clusters L, in [2, 255]")->capture_default_str();
  cmd->add_option("--method", o.method, "hewcvt | ewcvt | kmeans")->capture_default_str();
  cmd->add_option("--lambda", o.lambda, "edge-term weight (intensities in [0,1], n̂ a fraction); default 0.015 for hewcvt (with --bias auto or "
                  "off: max(0.015, 8 x noise sigma^2)), 0.01 for ewcvt");
  cmd->add_option("--omega", o.omega, "ω-ring radius in voxels, [1, 10]")->capture_default_str();
  cmd->add_option("--seed", o.seed, "random initialisation from this seed (default: deterministic histogram init)");
  cmd->add_option("--random-candidates", o.random_candidates,
                  "random init with the bias field (auto, on) or HEWCVT's interior centroids: converge this many seeded random starts by 1D k-means, keep the "
                  "lowest-energy one (default 16)");
  cmd->add_option("--init", o.init, "histogram | quantile | random (default histogram; random when --seed is given)");
  cmd->add_option("--max-iter", o.max_iter, "maximum iterations")->capture_default_str();
  cmd->add_option("--mask", o.mask, "only voxels where this label image is non-zero are clustered (labels 1..L; outside 0)");
  cmd->add_option("--bias", o.bias,
                  "joint bias-field correction: auto (default: the degree, none included, chosen by held-out cross-class "
                  "model selection) | on (always fitted) | off (the paper)")
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->capture_default_str();
  cmd->add_option("--lambda-noise", o.lambda_noise,
                  "when --lambda is not given: lambda = this x (estimated noise sigma)^2; 0 = fixed lambda (also with --bias off)");
  cmd->add_option("--bias-degree", o.bias_degree, "--bias on: total degree of the log bias-field polynomial, [1, 7]");
  cmd->add_option("--bias-max-degree", o.bias_max_degree, "--bias auto: the highest candidate degree, [1, 7] (default 5)");
  cmd->add_option("--bias-degree-strong", o.bias_strong_degree,
                  "--bias on: degree once the fitted log field spreads more than 0.05 (strong non-uniformity); <= "
                  "--bias-degree: never (default 5)");
  cmd->add_option("--interior-centroids", o.interior,
                  "HEWCVT: centroids from voxels whose ring neighbours share their label (partial volume left out): "
                  "on (default, bias on or off) | off (the paper's update)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_option("--bias-iterations", o.bias_iterations, "refit the bias field during the first N iterations");
  cmd->add_option("--pv-volumes", o.pv_volumes,
                  "after the iteration, move the class boundaries so that each class holds its partial-volume volume: "
                  "on (default) | off (the paper's assignment)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_option("--pv-max-shift", o.pv_max_shift,
                  "--pv-volumes on: the largest shift of a class boundary, as a fraction of the gap between the two centroids, "
                  "[0, 0.5] (default 0.035)");
  cmd->add_option("--denoise", o.denoise,
                  "before segmenting, smooth the intensities just enough to bring the noise to this fraction of the smallest "
                  "tissue contrast; images below it are unchanged; 0 = off (the paper) (default 0.14)");
  add_read_options(cmd, o.read);
}

segment::SegmentParams to_params(const SegmentOptions& o) {
  segment::SegmentParams p;
  p.method = segment::parse_segment_method(o.method);
  p.classes = o.classes;
  p.lambda = o.lambda;
  p.omega = o.omega;
  p.max_iterations = o.max_iter;
  p.bias = o.bias != "off";
  p.bias_select = o.bias == "auto";
  p.interior_centroids = o.interior == "on";
  p.pv_volumes = o.pv_volumes == "on";
  if (o.pv_max_shift) p.pv_max_shift = *o.pv_max_shift;
  if (o.denoise) p.noise_filter_target = *o.denoise;
  if (o.lambda_noise) {
    p.lambda_noise_scale = *o.lambda_noise;
    if (*o.lambda_noise == 0) p.lambda_noise_scale_no_bias = 0;  // 0: a fixed λ, with the bias off too
  }
  if (o.bias_degree) p.bias_degree = *o.bias_degree;
  if (o.bias_max_degree) p.bias_max_degree = *o.bias_max_degree;
  if (o.bias_strong_degree) p.bias_strong_degree = *o.bias_strong_degree;
  if (o.bias_iterations) p.bias_iterations = *o.bias_iterations;
  if (o.random_candidates) p.random_candidates = *o.random_candidates;
  if (o.seed) {
    p.seed = *o.seed;
    p.init = segment::SegmentInit::Random;
  }
  if (!o.init.empty()) p.init = segment::parse_segment_init(o.init);
  segment::validate_segment_params(p);
  return p;
}

segment::SegmentResult segment_on(gpu::Context* ctx, const Volume& image, const LabelVolume* mask, const segment::SegmentParams& p) {
  return ctx ? gpu::segment_volume_gpu(*ctx, image, mask, p) : segment::segment_volume(image, mask, p);
}

segment::SegmentResult segment_on(gpu::Context* ctx, Volume&& image, const LabelVolume* mask, const segment::SegmentParams& p) {
  return ctx ? gpu::segment_volume_gpu(*ctx, std::move(image), mask, p)
             : segment::segment_volume(std::move(image), mask, p);
}

}  // namespace hewmesh::tool
