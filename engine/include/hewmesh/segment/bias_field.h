// Smooth multiplicative intensity non-uniformity (bias field) estimated jointly with the clustering, in the
// spirit of FSL FAST and N4 (beyond the paper: where the non-uniformity exceeds the tissue contrast, no
// global clustering separates the tissues).
//
// Model: f_i = b(x_i) · c_{l(i)} · (1 + noise), log b a polynomial of total degree ≤ `degree` in Legendre
// polynomials of the grid coordinates scaled to [−1, 1] (degree 3: 20 terms). Given the current labels and
// centroids, log b is the weighted least-squares fit of the log-residuals r_i = log f_i − log c_{l(i)} over
// clustered voxels with f_i > min_intensity whose class centroid is at least min_class_fraction of the
// brightest one (the dark background/air class carries no bias information), on every `subsample`-th voxel
// along each axis. Weights: 1 / variance of each class's residuals about the previous field (equal weights
// at the first fit); residuals further than max_log_residual from the previous field are left out (partial
// volume). The field is normalised to mean log b = 0 over the fitted voxels, so centroids keep their scale.
#pragma once
#include <hewmesh/volume.h>

#include <cstdint>
#include <span>
#include <vector>

namespace hewmesh {

struct BiasFieldParams {
  int degree = 3;
  float min_intensity = 0.01f;     // in [0,1] scaled units
  // 0.5: in T1 only GM and WM; CSF (about 0.4 of WM) is mostly partial volume at 1–3 mm and its residuals
  // say more about the sulci than about the field (0.15, which let CSF in, measured 0.3 SA lower on the
  // real 3 mm T1 and GM Dice 0.896 instead of 0.928 against FAST on nii2mesh).
  double min_class_fraction = 0.5;
  int subsample = 2;
  // Voxels more than 10% off the previous field (partial volume, deep-GM nuclei labelled WM) are left out.
  double max_log_residual = 0.1;
  int threads = 0;
};

struct BiasField {
  int degree = 0;
  std::vector<std::array<int, 3>> terms;  // Legendre degrees (a, b, c) of each term
  std::vector<double> coefficients;       // empty: b ≡ 1
  int64_t fitted_voxels = 0;
  bool fitted() const { return !coefficients.empty(); }
};

// Fit log b to the residuals; `previous` (may be unfitted, of any degree) gives the class weights and the
// outlier test.
BiasField fit_bias_field(const Grid& grid, std::span<const float> f, std::span<const uint8_t> inside,
                         std::span<const uint8_t> labels, std::span<const float> centroids, const BiasField& previous,
                         const BiasFieldParams& p);
// g_i = f_i / b(x_i) on clustered voxels (g = f elsewhere); reports the range of b over clustered voxels.
void correct_bias(const Grid& grid, const BiasField& field, std::span<const float> f, std::span<const uint8_t> inside,
                  std::span<float> g, double* bmin, double* bmax, int threads);

}  // namespace hewmesh
