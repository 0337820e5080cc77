// 1-D k-means (Lloyd's algorithm) on an intensity histogram, used to converge random starts (random_start
// in initial_centroids.h) before the 3-D iteration.
//
// The clustered [0, 1] intensities are binned; each non-empty bin stands for its voxels at their mean
// intensity. The bins are sorted, so every cluster is a run of bins between two splits: one Lloyd
// iteration finds the L − 1 splits (the first bin nearer to c_{k+1} than to c_k) by binary search and the
// cluster means from prefix sums, O(L log B) for B non-empty bins. Lloyd stops when no bin changes
// cluster; where classes overlap it creeps towards that fixed point over many iterations, and stopping
// early would leave start-dependent centroids, hence the large default bound.
#pragma once
#include <hewmesh/segment/cvt_input.h>

#include <vector>

namespace hewmesh::segment {

// The non-empty bins of a `bins`-bin histogram of in.f over the clustered voxels (bin b holds
// f ∈ [b/bins, (b+1)/bins), f = 1 in the last bin), in ascending order: value = the bin's mean intensity,
// count = its voxels, sum = the sum of their intensities. bins ≥ 1.
struct Histogram1D {
  std::vector<double> value, count, sum;
};
Histogram1D histogram_1d(const CvtInput& in, int bins = 4096);

// Lloyd iterations from the centroids `c` (L ≥ 1 values in [0, 1], any order) until no bin changes cluster
// or after max_iterations; an empty cluster keeps its centroid. polish: then coordinate descent on the
// splits (each split moved to the position between its neighbours that minimises the two adjacent
// clusters' squared error, until no split moves; a Lloyd fixed point on a fine histogram can be one of many
// shallow local minima) and the means of the final runs. Returns the L centroids, sorted ascending unless
// polish moved them (they stay in split order). sse (may be null): Σ_bins count · (value − c_k)² over each
// bin's cluster k.
std::vector<float> lloyd_1d(const Histogram1D& h, std::vector<float> c, int max_iterations, bool polish, double* sse);

// lloyd_1d on the 4096-bin histogram of `in` from `c`, without polishing: sorted centroids.
std::vector<float> kmeans_1d_refine(const CvtInput& in, std::vector<float> c, int max_iterations = 1000000);

}  // namespace hewmesh::segment
