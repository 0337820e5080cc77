// Private to engine/segment: the Legendre basis of the log bias field (bias_field.h) and the selection of
// the voxels a fit uses with their log-residuals, shared by fit_bias_field and select_bias_field.
#pragma once
#include <hewmesh/segment/bias_field.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace hewmesh::segment::detail {

// Legendre polynomials P_0..P_deg at t ∈ [−1, 1].
inline void legendre(double t, int deg, double* out) {
  out[0] = 1.0;
  if (deg >= 1) out[1] = t;
  for (int k = 2; k <= deg; ++k) out[k] = ((2 * k - 1) * t * out[k - 1] - (k - 1) * out[k - 2]) / k;
}

// Per-axis tables: P[a][x] for a ≤ deg, x over the axis.
inline std::vector<std::vector<double>> axis_table(int64_t n, int deg) {
  std::vector<std::vector<double>> P(static_cast<std::size_t>(deg) + 1, std::vector<double>(static_cast<std::size_t>(n)));
  double v[8];
  for (int64_t x = 0; x < n; ++x) {
    const double t = n > 1 ? 2.0 * double(x) / double(n - 1) - 1.0 : 0.0;
    legendre(t, deg, v);
    for (int a = 0; a <= deg; ++a) P[static_cast<std::size_t>(a)][static_cast<std::size_t>(x)] = v[a];
  }
  return P;
}

inline std::vector<std::array<int, 3>> terms_of(int deg) {
  std::vector<std::array<int, 3>> t;
  for (int c = 0; c <= deg; ++c)
    for (int b = 0; b + c <= deg; ++b)
      for (int a = 0; a + b + c <= deg; ++a) t.push_back({a, b, c});
  return t;
}

struct Tables {
  std::vector<std::vector<double>> px, py, pz;
  Tables(const Grid& g, int deg) : px(axis_table(g.dims[0], deg)), py(axis_table(g.dims[1], deg)), pz(axis_table(g.dims[2], deg)) {}
};

// log b at every x of row (y, z): Σ_a r_a P_a(x) with r_a = Σ_{terms (a,b,c)} coef · P_b(y) P_c(z).
inline void row_coefficients(const BiasField& f, const Tables& T, int64_t y, int64_t z, std::vector<double>& r) {
  r.assign(static_cast<std::size_t>(f.degree) + 1, 0.0);
  for (std::size_t t = 0; t < f.terms.size(); ++t) {
    const auto& d = f.terms[t];
    r[static_cast<std::size_t>(d[0])] += f.coefficients[t] * T.py[static_cast<std::size_t>(d[1])][static_cast<std::size_t>(y)] *
                                         T.pz[static_cast<std::size_t>(d[2])][static_cast<std::size_t>(z)];
  }
}

inline double eval_row(const std::vector<double>& r, const Tables& T, int64_t x) {
  double s = 0;
  for (std::size_t a = 0; a < r.size(); ++a) s += r[a] * T.px[a][static_cast<std::size_t>(x)];
  return s;
}

// eval_row at every x of the row: out[x] for x < nx (out resized), the same sums in the same order.
inline void eval_row_all(const std::vector<double>& r, const Tables& T, int64_t nx, std::vector<double>& out) {
  out.assign(static_cast<std::size_t>(nx), 0.0);
  for (std::size_t a = 0; a < r.size(); ++a) {
    const double ra = r[a];
    const double* p = T.px[a].data();
    for (std::size_t x = 0; x < out.size(); ++x) out[x] += ra * p[x];
  }
}

// Which voxels a fit uses and their log-residuals r_i = log f_i − logc_k, with the per-class weights
// (1 / variance about the previous field), offsets and outlier bands.
struct Residuals {
  const Grid& grid;
  IntensityView f;
  ClusterFlags inside;
  std::span<const uint8_t> labels;
  const BiasFieldParams& p;
  const Tables& tab;
  bool have_prev;
  std::vector<uint8_t> use;    // classes bright enough to carry bias information
  std::vector<double> logc;    // log c_k, plus the class's mean log-residual once refined
  std::vector<double> wclass;  // 1 / the class's residual variance (1 at the first fit)
  std::vector<double> band;    // the class's outlier band about the previous field

  Residuals(const Grid& g, IntensityView f_, ClusterFlags inside_, std::span<const uint8_t> labels_,
            std::span<const float> centroids, const BiasFieldParams& params, const Tables& tables, bool prev)
      : grid(g), f(f_), inside(inside_), labels(labels_), p(params), tab(tables), have_prev(prev),
        use(centroids.size()), logc(centroids.size()), wclass(centroids.size(), 1.0),
        band(centroids.size(), params.max_log_residual) {
    const float cmax = *std::max_element(centroids.begin(), centroids.end());
    for (std::size_t k = 0; k < centroids.size(); ++k) {
      use[k] = centroids[k] > 0 && centroids[k] >= p.min_class_fraction * cmax;
      logc[k] = use[k] ? std::log(double(centroids[k])) : 0.0;
    }
  }

  // Whether voxel (x, y, z) is fitted, with its residual *r and class *k; prow: the previous field's row.
  bool operator()(int64_t x, int64_t y, int64_t z, const std::vector<double>& prow, double* r, std::size_t* k) const {
    const int64_t nx = grid.dims[0], ny = grid.dims[1], nz = grid.dims[2];
    const auto i = static_cast<std::size_t>(x + nx * (y + ny * z));
    if (!inside[i] || f[i] < p.min_intensity) return false;
    *k = labels[i];
    if (!use[*k]) return false;
    if (p.interior_only) {  // a face neighbour in another class or outside: partial volume, left out
      if (x == 0 || y == 0 || z == 0 || x + 1 == nx || y + 1 == ny || z + 1 == nz) return false;
      const std::size_t sy = static_cast<std::size_t>(nx), sz = static_cast<std::size_t>(nx * ny);
      for (const std::size_t j : {i - 1, i + 1, i - sy, i + sy, i - sz, i + sz})
        if (!inside[j] || labels[j] != *k) return false;
    }
    *r = std::log(double(f[i])) - logc[*k];
    if (have_prev) {
      const double dev = *r - eval_row(prow, tab, x);
      if (std::abs(dev) > band[*k]) return false;
    }
    return true;
  }

  // With a previous field: each class's spread about it (on voxels within max_log_residual) gives its
  // weight and its outlier band (band_sigmas · σ_k clamped to [min_log_band, max_log_residual]), and its
  // mean deviation its log offset (Jensen's bias of log under noise, and the partial-volume shift of thin
  // classes, would otherwise show up as a spatial field where that class gathers).
  void measure_classes(const BiasField& previous) {
    const std::size_t L = use.size();
    const int64_t nx = grid.dims[0], ny = grid.dims[1], nz = grid.dims[2], s = std::max(1, p.subsample);
    std::vector<double> sum(L, 0), sq(L, 0), cnt(L, 0), prow;
    for (int64_t z = 0; z < nz; z += s)
      for (int64_t y = 0; y < ny; y += s) {
        row_coefficients(previous, tab, y, z, prow);
        for (int64_t x = 0; x < nx; x += s) {
          double r;
          std::size_t k;
          if (!(*this)(x, y, z, prow, &r, &k)) continue;
          const double dev = r - eval_row(prow, tab, x);
          sum[k] += dev;
          sq[k] += dev * dev;
          cnt[k] += 1;
        }
      }
    for (std::size_t k = 0; k < L; ++k)
      if (cnt[k] > 1) {
        const double var = std::max(1e-6, sq[k] / cnt[k] - (sum[k] / cnt[k]) * (sum[k] / cnt[k]));
        wclass[k] = 1.0 / var;
      }
    if (p.class_log_offsets)
      for (std::size_t k = 0; k < L; ++k)
        if (cnt[k] > 1) logc[k] += sum[k] / cnt[k];
    for (std::size_t k = 0; k < L; ++k)
      if (cnt[k] > 1) band[k] = std::clamp(p.band_sigmas * std::sqrt(1.0 / wclass[k]), p.min_log_band, p.max_log_residual);
  }
};

}  // namespace hewmesh::segment::detail
