// Model selection for the bias field of bias_field.h: the field is fitted only as far as held-out data
// support it, and only where every tissue class agrees on it.
//
// The voxels and log-residuals are those of fit_bias_field (clustered interior voxels of the classes bright
// enough to carry bias information, r_i = log f_i − log c_{l(i)}, within each class's band about the
// previous field; every `subsample`-th voxel along each axis). They are split into two folds by a 3-D
// checkerboard of cubes of `block` voxels. For each candidate degree d = 0 (no field), 1, …, max_degree, log b
// is fitted by weighted least squares with a free log offset per class (the offsets absorb what a class's
// centroid misses; a field is what is left in common), class weights w_k = 1 / σ_k², σ_k the class's
// residual SD about the max-degree fit. Each candidate gets two held-out gains, the decrease of
// Σ w_k (r_i − offset_k − log b(x_i))² over voxels the fit did not see, in units of one voxel's expected
// weighted squared residual (so a gain of g is worth g voxels of noise):
//  * spatial: fitted on one fold, scored on the other, both ways summed. A field that fits noise scores
//    below 0.
//  * cross-class: for each class j, fitted on the other classes of one fold and scored on class j in the
//    other fold, both ways, summed over j. A multiplicative non-uniformity scales every tissue alike, so a
//    field fitted on the other tissues predicts class j; intensity that varies across the brain in one tissue
//    only (anatomy) does not carry over, and the field it pulls costs the tissues it does not belong to.
// The chosen degree maximises cross-class gain − penalty · (terms − 1) among the degrees whose spatial gain
// is positive; 0 (b ≡ 1) when none scores above 0. With fewer than two classes that have `min_class_voxels`
// fitted voxels in each fold there is no cross-class test and the spatial score decides (a field and a
// one-tissue intensity trend cannot be told apart then; the selection says so). The field returned is the
// fit of the chosen degree to both folds, normalised to a weighted mean log b of 0 over its voxels like
// fit_bias_field's.
#pragma once
#include <hewmesh/segment/cluster_mask.h>
#include <hewmesh/segment/bias_field.h>
#include <hewmesh/volume.h>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace hewmesh::segment {

struct BiasSelectionParams {
  int max_degree = 5;              // highest candidate degree, [1, 7]
  int block = 16;                  // checkerboard cube edge in voxels, ≥ 1
  // Gain a term must add, in voxels of noise; < 0: ln of the number of scored voxels (BIC).
  double penalty = -1;
  int64_t min_class_voxels = 50;   // fitted voxels a class needs in each fold to be scored on its own
  // false: the spatial score decides even with several classes (a trial fit, whose labels the
  // cross-class test of later fits can then rely on; see SegmentParams::bias_trial_refits).
  bool cross_class = true;
};

// One candidate degree's scores, gains in voxels of noise (see above) and relative to the held-out
// weighted residual without a field (heldout_fraction, cross_class_fraction: share of it explained).
struct BiasCandidate {
  int degree = 0;
  int terms = 1;                   // polynomial terms including the constant
  double heldout_gain = 0, cross_class_gain = 0;
  double heldout_fraction = 0, cross_class_fraction = 0;
  double log_sd = 0;               // weighted SD of log b of this degree's fit to both folds
};

struct BiasSelection {
  BiasField field;                       // the chosen field (unfitted: b ≡ 1)
  int degree = 0;                        // the chosen degree, 0 = no field
  std::vector<BiasCandidate> candidates;  // degrees 0 … max_degree, in order
  int classes_scored = 0;                // classes with enough voxels for the cross-class test
  double penalty = 0;                    // the penalty per term used
  int64_t scored_voxels = 0;             // voxels in both folds
  std::string reason;                    // one line: why this degree
};

// f: n intensities in [0,1]; inside: n flags; labels: n class indices < centroids.size(); centroids: L > 0
// generators; previous: the last field (may be unfitted), whose band selects the voxels; fit: the voxel
// selection parameters of fit_bias_field (degree, strong_degree and class_log_offsets are not used here).
// Throws Error(Internal) for sel.max_degree ∉ [1, 7] or sel.block < 1.
BiasSelection select_bias_field(const Grid& grid, IntensityView f, ClusterFlags inside,
                                std::span<const uint8_t> labels, std::span<const float> centroids,
                                const BiasField& previous, const BiasFieldParams& fit, const BiasSelectionParams& sel);

}  // namespace hewmesh::segment
