// The initial generators C_0 of the CVT segmentation (SegmentInit in segment.h): L centroids in the
// [0, 1] units of CvtInput::f, sorted ascending, pairwise distinct.
//
//  * histogram_centroids: the globally optimal 1-D k-means (multi-level Otsu) of a 256-bin histogram of
//    the clustered intensities, by dynamic programming over the bin boundaries, O(L · 256²); the centroids
//    are the segments' voxel means. Deterministic; it does not fall into the local minima that quantiles
//    give when one class (the background) holds most voxels.
//  * quantile_centroids: from a 4096-bin histogram, the bin means at the (k + ½)/L quantiles of the
//    clustered voxels; if one bin holds more than 1/L of them (a masked background, CT air) it seeds the
//    first centroid and the others are the (k + ½)/(L − 1) quantiles of the rest. Deterministic.
//  * random_start: the paper's step (1), the intensities of L random clustered voxels, optionally
//    converged by 1-D k-means over several candidates (kmeans_1d.h).
//
// In both histogram initialisers, centroids that coincide (fewer distinct intensities than classes) are
// pulled apart: c_k ≤ c_{k−1} becomes c_{k−1} + 1/(4L); a missing one is 1.
#pragma once
#include <hewmesh/segment/cvt_input.h>
#include <hewmesh/segment/segment.h>

#include <cstdint>
#include <vector>

namespace hewmesh::segment {

// classes = L in [2, 255]; in has at least one clustered voxel.
std::vector<float> histogram_centroids(const CvtInput& in, int classes);
std::vector<float> quantile_centroids(const CvtInput& in, int classes);

// The random start from `seed` (std::mt19937_64). candidates = 0: the intensities of L random clustered
// voxels with distinct intensities, sorted (the paper's start). candidates ≥ 1: that many such L-tuples
// drawn in turn from the one seeded generator (the first is the candidates = 0 start), each converged by
// lloyd_1d with polishing on a 64-bin histogram (whose k-means energy has few local minima); the one with
// the lowest 1-D k-means energy (the first on ties) is then converged, polished, on the 4096-bin histogram.
// Reproducible per seed. Throws Error(InvalidInput) when 200 000 draws find fewer than L distinct
// intensities.
std::vector<float> random_start(const CvtInput& in, int classes, uint64_t seed, int candidates);

// The initial generators of p.init (p valid, see validate_segment_params). SegmentInit::Random uses
// random_start with p.random_candidates candidates when the bias field is on or the HEWCVT update uses
// interior centroids (interior_centroids(p), cvt_update.h), and the unconverged random intensities
// (candidates = 0, the paper) otherwise.
std::vector<float> initial_centroids(const CvtInput& in, const SegmentParams& p);

}  // namespace hewmesh::segment
