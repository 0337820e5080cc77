// Tissue volumes under partial volume: the expected voxel count of each class when every voxel may be a
// mixture of two classes adjacent in intensity (the mixel model of Santago & Gage 1993, as in FSL FAST's
// partial-volume estimate), taken from the intensity histogram alone.
//
// Model: a voxel's noise-free intensity s lies on the chain of pure intensities c_(1) < … < c_(m) of the
// tissue classes sorted by centroid; s between c_(j) and c_(j+1) is the mixture of fraction
// (c_(j+1) − s) / (c_(j+1) − c_(j)) of class (j) and the rest of class (j+1); s below c_(1) or above c_(m)
// is pure. The observed intensity is s plus Gaussian noise of SD σ. The distribution of s is estimated
// without a parametric form, as the nonparametric maximum-likelihood mixture over a grid of positions
// (EM from the histogram, `bins` bins over the intensity range), in two stages: on a uniform grid of step
// σ / 2, whose peaks near the generators give the pure intensities (generators averaged over partial-
// volume voxels sit between them), then on the chain through those pure intensities (each one a
// position, `positions_per_pair` − 1 mixtures between each two, pure tails outside). Each class's
// expected volume is the sum over the positions of weight × fraction. A thin structure whose voxels are
// all mixtures (a sulcus one voxel wide, blurred) keeps its volume here, while a hard threshold at the
// midpoint of two generators loses it.
//
// A masked background (the darkest class, when at least half its voxels hold the minimum intensity
// exactly, g = 0, as in skull-stripped images; correct_bias keeps g = 0 exactly where f = 0) is no tissue: it is left out of the chain and keeps its count.
#pragma once
#include <hewmesh/segment/cvt_input.h>

#include <cstdint>
#include <span>
#include <vector>

namespace hewmesh::segment {

struct PvVolumeParams {
  int bins = 256;                 // histogram bins over the chain voxels' intensity range, ≥ 16
  int positions_per_pair = 32;    // chain positions per gap between two pure intensities, ≥ 2
  int search_iterations = 500;    // EM iterations of stage 1, ≥ 1
  int iterations = 2000;          // EM iterations of stage 2, ≥ 1
};

struct PvVolumes {
  std::vector<double> voxels;      // L expected voxel counts, in class index order (sum: clustered voxels)
  std::vector<double> pure;        // L pure intensities found (g units; 0 for the background; empty
                                   // when not estimated)
  int background = -1;             // the class left out as a masked background (−1: none)
  int64_t chain_voxels = 0;        // voxels whose volume the model distributes
  bool estimated = false;          // false: σ ≤ 0, fewer than two tissue classes or equal centroids
                                   // (voxels then holds the current counts)
};

// g: n intensities (bias-corrected, [0,1] units); labels: n class indices < L; centroids: L generators of
// the same units; sigma: the noise SD in those units (estimate_noise_sigma, edge_lambda.h).
PvVolumes estimate_pv_volumes(const CvtInput& in, IntensityView g, std::span<const uint8_t> labels,
                              std::span<const float> centroids, double sigma, const PvVolumeParams& p = {});

}  // namespace hewmesh::segment
