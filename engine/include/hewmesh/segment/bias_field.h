// Smooth multiplicative intensity non-uniformity (bias field) estimated jointly with the clustering, in the
// spirit of FSL FAST and N4 (beyond the paper: where the non-uniformity exceeds the tissue contrast, no
// global clustering separates the tissues).
//
// Model: f_i = b(x_i) · c_{l(i)} · (1 + noise), log b a polynomial of total degree ≤ `degree` in Legendre
// polynomials of the grid coordinates scaled to [−1, 1] (degree 3: 20 terms; 5: 56 terms for strong
// fields, see BiasFieldParams::strong_degree). Given the current labels and centroids, log b is the
// weighted least-squares fit of the log-residuals r_i = log f_i − log c_{l(i)} over clustered voxels with
// f_i ≥ min_intensity whose class centroid is at least min_class_fraction of the brightest one (the dark
// background/air class carries no bias information), on every `subsample`-th voxel along each axis.
// Weights: 1 / variance of each class's residuals about the previous field (equal weights at the first
// fit); residuals outside a per-class band about the previous field are left out (partial volume; see
// BiasFieldParams). The field is normalised to mean log b = 0 over the fitted voxels, so centroids keep
// their scale. The method and its measurements: docs/method/segmentation.md.
#pragma once
#include <hewmesh/segment/cluster_mask.h>
#include <hewmesh/segment/intensities.h>
#include <hewmesh/volume.h>

#include <cstdint>
#include <span>
#include <vector>

namespace hewmesh::segment {

struct BiasFieldParams {
  int degree = 3;                  // [1, 7]
  // Strong fields: once a fit made with a previous field has a weighted SD of log b over its fitted voxels
  // above strong_log_sd, that and every later fit use strong_degree (≤ degree: never). The default
  // threshold separates 20% from 40% non-uniformity (docs/method/segmentation.md).
  int strong_degree = 5;           // ≤ 7
  double strong_log_sd = 0.05;     // in log intensity
  float min_intensity = 0.01f;     // in [0,1] scaled units
  double min_class_fraction = 0.15;  // of the brightest centroid
  // Only voxels whose 6 face neighbours are clustered and share their label: boundary voxels are partial
  // volume (thin sulcal CSF above all), whose residuals say more about the anatomy than about the field.
  bool interior_only = true;
  // With a previous field: fit r_i − m_k, m_k the class's mean log-residual about it, instead of r_i.
  bool class_log_offsets = true;
  int subsample = 2;               // fit every s-th voxel along each axis (≤ 1: every voxel)
  // Outliers (partial volume, deep-GM nuclei labelled WM): the class spreads σ_k are measured on voxels
  // within max_log_residual of the previous field; the fit keeps those within band_sigmas · σ_k, clamped
  // to [min_log_band, max_log_residual] (a wide band while the field is still far off, ~10% once it fits).
  double max_log_residual = 0.4;   // in log intensity
  double band_sigmas = 2.0;
  double min_log_band = 0.1;       // in log intensity
  int threads = 0;                 // 0 = all hardware threads
};

struct BiasField {
  int degree = 0;
  std::vector<std::array<int, 3>> terms;  // Legendre degrees (a, b, c) of each term
  std::vector<double> coefficients;       // empty: b ≡ 1
  int64_t fitted_voxels = 0;
  double log_sd = 0;                      // weighted standard deviation of log b over the fitted voxels
  bool refined = false;                   // fitted with a previous field (class weights, offsets, band)
  bool fitted() const { return !coefficients.empty(); }
};

// Fits log b to the residuals. f: n intensities in [0,1] (grid.voxel_count() = n); inside: n flags (1 =
// clustered); labels: n class indices < centroids.size(); centroids: L > 0 generators of the same units;
// previous: the last fit (may be unfitted, of any degree), which gives the class weights, offsets and the
// outlier band. Returns an unfitted field (b ≡ 1) when fewer than 4 voxels per term qualify. Throws
// Error(Internal) for p.degree ∉ [1, 7] or p.strong_degree > 7.
BiasField fit_bias_field(const Grid& grid, IntensityView f, ClusterFlags inside,
                         std::span<const uint8_t> labels, std::span<const float> centroids, const BiasField& previous,
                         const BiasFieldParams& p);
// g_i = f_i / b(x_i) on clustered voxels, g_i = f_i elsewhere (f, inside: n values each), coded for the
// range [0, min(max_i g_i, 4 · max_i f_i)]: a voxel beyond 4 × the brightest intensity (only where the
// field extrapolates below 1/4, far outside any tissue) is stored at the cap, and g_i = 0 exactly where
// f_i = 0 (the image's minimum: a brain-extracted scan's background stays recognisable from g). An unfitted field (b ≡ 1) returns an empty store: g is f itself, and no
// copy is made. bmin, bmax (may be null): the range of b over clustered voxels (1 and 1 for an unfitted
// field). threads: 0 = all hardware threads.
Intensities correct_bias(const Grid& grid, const BiasField& field, IntensityView f, ClusterFlags inside,
                         double* bmin, double* bmax, int threads);

}  // namespace hewmesh::segment
