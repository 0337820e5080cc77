#include <hewmesh/error.h>
#include <hewmesh/segment/bias_field.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "../core/parallel.h"
#include "bias_basis.h"

namespace hewmesh::segment {

namespace {

using namespace detail;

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

BiasField fit_bias_field(const Grid& grid, IntensityView f, ClusterFlags inside,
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

namespace {
constexpr double kMaxCorrectedRatio = 4.0;
}  // namespace

Intensities correct_bias(const Grid& grid, const BiasField& field, IntensityView f, ClusterFlags inside,
                         double* bmin, double* bmax, int threads) {
  const int64_t nx = grid.dims[0], ny = grid.dims[1], nz = grid.dims[2];
  threads = core::detail::resolve_threads(threads);
  if (!field.fitted()) {
    if (bmin) *bmin = 1;
    if (bmax) *bmax = 1;
    return {};
  }
  const Tables tab(grid, field.degree);
  // Pass 1: the range of log b over the clustered voxels, and the largest log g = log f − log b (log f
  // from a table over f's codes), which sets g's range.
  std::vector<double> log_f(Intensities::kMaxCode + 1, -1e300);
  for (uint32_t q = 1; q <= Intensities::kMaxCode; ++q) log_f[q] = std::log(double(float(q) * f.step()));
  const std::span<const uint16_t> code = f.codes();
  std::vector<double> lo(static_cast<std::size_t>(threads), 1e300), hi(static_cast<std::size_t>(threads), -1e300);
  std::vector<double> log_g(static_cast<std::size_t>(threads), -1e300);
  std::vector<uint16_t> fmax(static_cast<std::size_t>(threads), 0);
  core::detail::parallel_ranges(nz, threads, [&](int64_t z0, int64_t z1, int part) {
    std::vector<double> r, row;
    double mn = 1e300, mx = -1e300, lg = -1e300;
    uint16_t fm = 0;
    for (int64_t z = z0; z < z1; ++z)
      for (int64_t y = 0; y < ny; ++y) {
        row_coefficients(field, tab, y, z, r);
        eval_row_all(r, tab, nx, row);
        for (int64_t x = 0; x < nx; ++x) {
          const auto i = static_cast<std::size_t>(x + nx * (y + ny * z));
          if (!inside[i]) continue;
          const double lb = row[static_cast<std::size_t>(x)];
          mn = std::min(mn, lb);
          mx = std::max(mx, lb);
          lg = std::max(lg, log_f[code[i]] - lb);
          fm = std::max(fm, code[i]);
        }
      }
    lo[static_cast<std::size_t>(part)] = mn;
    hi[static_cast<std::size_t>(part)] = mx;
    log_g[static_cast<std::size_t>(part)] = lg;
    fmax[static_cast<std::size_t>(part)] = fm;
  });
  if (bmin) *bmin = std::exp(*std::min_element(lo.begin(), lo.end()));
  if (bmax) *bmax = std::exp(*std::max_element(hi.begin(), hi.end()));
  // g's range: its largest value, but at most kMaxCorrectedRatio × the largest f, so that a few voxels
  // where the field extrapolates towards 0 (a scan's corners) do not coarsen the codes of all the others;
  // such a voxel is stored at the cap.
  const double f_max = std::max(1.0, double(*std::max_element(fmax.begin(), fmax.end()))) * double(f.step());
  const double g_max = std::exp(*std::max_element(log_g.begin(), log_g.end())) * (1 + 1e-6);
  Intensities g(f.size(), std::max(f_max, std::min(g_max, kMaxCorrectedRatio * f_max)));
  // Pass 2: g = f / b.
  core::detail::parallel_ranges(nz, threads, [&](int64_t z0, int64_t z1, int) {
    std::vector<double> r, row;
    for (int64_t z = z0; z < z1; ++z)
      for (int64_t y = 0; y < ny; ++y) {
        row_coefficients(field, tab, y, z, r);
        eval_row_all(r, tab, nx, row);
        for (int64_t x = 0; x < nx; ++x) {
          const auto i = static_cast<std::size_t>(x + nx * (y + ny * z));
          if (!inside[i] || code[i] == 0) {
            g.set(i, double(f[i]));
            continue;
          }
          // A voxel above the image's minimum stays above it (code ≥ 1): g = 0 exactly where f = 0.
          g.codes()[i] = std::max<uint16_t>(1, g.encode(double(f[i]) / std::exp(row[static_cast<std::size_t>(x)])));
        }
      }
  });
  return g;
}

}  // namespace hewmesh::segment
