#include <hewmesh/error.h>
#include <hewmesh/segment/bias_field.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "../core/parallel.h"

namespace hewmesh::segment {

namespace {

// Legendre polynomials P_0..P_deg at t ∈ [−1, 1].
void legendre(double t, int deg, double* out) {
  out[0] = 1.0;
  if (deg >= 1) out[1] = t;
  for (int k = 2; k <= deg; ++k) out[k] = ((2 * k - 1) * t * out[k - 1] - (k - 1) * out[k - 2]) / k;
}

// Per-axis tables: P[a][x] for a ≤ deg, x over the axis.
std::vector<std::vector<double>> axis_table(int64_t n, int deg) {
  std::vector<std::vector<double>> P(static_cast<std::size_t>(deg) + 1, std::vector<double>(static_cast<std::size_t>(n)));
  double v[8];
  for (int64_t x = 0; x < n; ++x) {
    const double t = n > 1 ? 2.0 * double(x) / double(n - 1) - 1.0 : 0.0;
    legendre(t, deg, v);
    for (int a = 0; a <= deg; ++a) P[static_cast<std::size_t>(a)][static_cast<std::size_t>(x)] = v[a];
  }
  return P;
}

std::vector<std::array<int, 3>> terms_of(int deg) {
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
void row_coefficients(const BiasField& f, const Tables& T, int64_t y, int64_t z, std::vector<double>& r) {
  r.assign(static_cast<std::size_t>(f.degree) + 1, 0.0);
  for (std::size_t t = 0; t < f.terms.size(); ++t) {
    const auto& d = f.terms[t];
    r[static_cast<std::size_t>(d[0])] += f.coefficients[t] * T.py[static_cast<std::size_t>(d[1])][static_cast<std::size_t>(y)] *
                                         T.pz[static_cast<std::size_t>(d[2])][static_cast<std::size_t>(z)];
  }
}

double eval_row(const std::vector<double>& r, const Tables& T, int64_t x) {
  double s = 0;
  for (std::size_t a = 0; a < r.size(); ++a) s += r[a] * T.px[a][static_cast<std::size_t>(x)];
  return s;
}

// The degree of a fit after `previous`: the strong degree once a refined fit spread more than
// strong_log_sd (and from then on), else p.degree.
int fit_degree(const BiasField& previous, const BiasFieldParams& p) {
  // A strong field leaves a residual that scales with it at the base degree, while the anatomy a higher
  // degree would also absorb does not: raise the degree once a refined fit (one made with a previous
  // field) spreads more than strong_log_sd, and keep it.
  if (previous.fitted() && p.strong_degree > p.degree &&
      (previous.degree >= p.strong_degree || (previous.refined && previous.log_sd > p.strong_log_sd)))
    return p.strong_degree;
  return p.degree;
}

// Which voxels a fit uses and their log-residuals r_i = log f_i − logc_k, with the per-class weights
// (1 / variance about the previous field), offsets and outlier bands.
struct Residuals {
  const Grid& grid;
  std::span<const float> f;
  std::span<const uint8_t> inside, labels;
  const BiasFieldParams& p;
  const Tables& tab;
  bool have_prev;
  std::vector<uint8_t> use;    // classes bright enough to carry bias information
  std::vector<double> logc;    // log c_k, plus the class's mean log-residual once refined
  std::vector<double> wclass;  // 1 / the class's residual variance (1 at the first fit)
  std::vector<double> band;    // the class's outlier band about the previous field

  Residuals(const Grid& g, std::span<const float> f_, std::span<const uint8_t> inside_, std::span<const uint8_t> labels_,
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

// The weighted normal equations M c = rhs of the fit over the subsampled grid, accumulated per z-slab
// part (M's lower triangle only), and the voxels used.
struct NormalEquations {
  Eigen::MatrixXd M;
  Eigen::VectorXd rhs;
  int64_t used = 0;
};

NormalEquations normal_equations(const Residuals& res, const BiasField& previous,
                                 const std::vector<std::array<int, 3>>& terms, int threads) {
  const Grid& grid = res.grid;
  const Tables& tab = res.tab;
  const std::size_t T = terms.size();
  const int64_t nx = grid.dims[0], ny = grid.dims[1], nz = grid.dims[2], s = std::max(1, res.p.subsample);
  const int64_t zs = (nz + s - 1) / s;
  struct Partial {
    Eigen::MatrixXd a;
    Eigen::VectorXd b;
    int64_t used = 0;
  };
  NormalEquations ne{Eigen::MatrixXd::Zero(Eigen::Index(T), Eigen::Index(T)), Eigen::VectorXd::Zero(Eigen::Index(T)), 0};
  // Sums by fixed chunks of slices merged in order: the same for any thread count.
  core::detail::with_threads(threads, [&] {
    core::detail::for_fixed_chunks<Partial>(
        static_cast<std::size_t>(zs), 2,
        [&](std::size_t zb, std::size_t ze, Partial& part) {
          part.a = Eigen::MatrixXd::Zero(Eigen::Index(T), Eigen::Index(T));
          part.b = Eigen::VectorXd::Zero(Eigen::Index(T));
          Eigen::VectorXd phi(static_cast<Eigen::Index>(T));
          std::vector<double> prow;
          for (auto zi = static_cast<int64_t>(zb); zi < static_cast<int64_t>(ze); ++zi) {
            const int64_t z = zi * s;
            for (int64_t y = 0; y < ny; y += s) {
              if (res.have_prev) row_coefficients(previous, tab, y, z, prow);
              for (int64_t x = 0; x < nx; x += s) {
                double r;
                std::size_t k;
                if (!res(x, y, z, prow, &r, &k)) continue;
                for (std::size_t t = 0; t < T; ++t) {
                  const auto& d = terms[t];
                  phi[Eigen::Index(t)] = tab.px[static_cast<std::size_t>(d[0])][static_cast<std::size_t>(x)] *
                                         tab.py[static_cast<std::size_t>(d[1])][static_cast<std::size_t>(y)] *
                                         tab.pz[static_cast<std::size_t>(d[2])][static_cast<std::size_t>(z)];
                }
                part.a.selfadjointView<Eigen::Lower>().rankUpdate(phi, res.wclass[k]);
                part.b += res.wclass[k] * r * phi;
                ++part.used;
              }
            }
          }
        },
        [&](const Partial& part) {
          ne.M += part.a;
          ne.rhs += part.b;
          ne.used += part.used;
        });
  });
  return ne;
}

// Solves the (regularised) normal equations into out's coefficients, normalised to mean log b = 0 over
// the fitted voxels, and sets out.log_sd.
void solve_field(NormalEquations& ne, BiasField& out) {
  const auto T = static_cast<std::size_t>(ne.rhs.size());
  Eigen::MatrixXd& M = ne.M;
  M = M.selfadjointView<Eigen::Lower>();
  M.diagonal().array() += 1e-9 * M.diagonal().maxCoeff();
  Eigen::VectorXd coef = M.ldlt().solve(ne.rhs);
  // Mean log b over the fitted voxels is (weighted) the constant term's share; remove it: b keeps the scale.
  // P_0 ≡ 1, so M's first column / M(0,0) holds the weighted means of the basis functions.
  const double wsum = M(0, 0);
  const double mean_log = wsum > 0 ? M.col(0).dot(coef) / wsum : 0.0;
  coef[0] -= mean_log;
  out.coefficients.assign(coef.data(), coef.data() + T);
  // Weighted spread of log b over the fitted voxels: c^T M c / Σw (the mean is now 0).
  out.log_sd = wsum > 0 ? std::sqrt(std::max(0.0, coef.dot(M * coef) / wsum)) : 0.0;
}

}  // namespace

BiasField fit_bias_field(const Grid& grid, std::span<const float> f, std::span<const uint8_t> inside,
                         std::span<const uint8_t> labels, std::span<const float> centroids, const BiasField& previous,
                         const BiasFieldParams& p) {
  HEWMESH_ASSERT(p.degree >= 1 && p.degree <= 7 && p.strong_degree <= 7, "bias degree out of range");
  BiasField out;
  const bool have_prev = previous.fitted();
  out.degree = fit_degree(previous, p);
  out.refined = have_prev;
  out.terms = terms_of(out.degree);
  const Tables tab(grid, std::max(out.degree, have_prev ? previous.degree : 1));
  Residuals res(grid, f, inside, labels, centroids, p, tab, have_prev);
  if (have_prev) res.measure_classes(previous);
  NormalEquations ne = normal_equations(res, previous, out.terms, core::detail::resolve_threads(p.threads));
  out.fitted_voxels = ne.used;
  if (out.fitted_voxels < static_cast<int64_t>(4 * out.terms.size())) return BiasField{};  // too little evidence: b ≡ 1
  solve_field(ne, out);
  return out;
}

void correct_bias(const Grid& grid, const BiasField& field, std::span<const float> f, std::span<const uint8_t> inside,
                  std::span<float> g, double* bmin, double* bmax, int threads) {
  const int64_t nx = grid.dims[0], ny = grid.dims[1], nz = grid.dims[2];
  threads = core::detail::resolve_threads(threads);
  if (!field.fitted()) {
    std::copy(f.begin(), f.end(), g.begin());
    if (bmin) *bmin = 1;
    if (bmax) *bmax = 1;
    return;
  }
  const Tables tab(grid, field.degree);
  std::vector<double> lo(static_cast<std::size_t>(threads), 1e300), hi(static_cast<std::size_t>(threads), -1e300);
  core::detail::parallel_ranges(nz, threads, [&](int64_t z0, int64_t z1, int part) {
    std::vector<double> r;
    double mn = 1e300, mx = -1e300;
    for (int64_t z = z0; z < z1; ++z)
      for (int64_t y = 0; y < ny; ++y) {
        row_coefficients(field, tab, y, z, r);
        for (int64_t x = 0; x < nx; ++x) {
          const auto i = static_cast<std::size_t>(x + nx * (y + ny * z));
          if (!inside[i]) {
            g[i] = f[i];
            continue;
          }
          const double b = std::exp(eval_row(r, tab, x));
          mn = std::min(mn, b);
          mx = std::max(mx, b);
          g[i] = static_cast<float>(double(f[i]) / b);
        }
      }
    lo[static_cast<std::size_t>(part)] = mn;
    hi[static_cast<std::size_t>(part)] = mx;
  });
  if (bmin) *bmin = *std::min_element(lo.begin(), lo.end());
  if (bmax) *bmax = *std::max_element(hi.begin(), hi.end());
}

}  // namespace hewmesh::segment
