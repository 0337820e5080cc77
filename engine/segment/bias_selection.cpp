#include <hewmesh/error.h>
#include <hewmesh/segment/bias_selection.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "../core/parallel.h"
#include "bias_basis.h"

namespace hewmesh::segment {

namespace {

using namespace detail;

constexpr int kFolds = 2;

// The moments of the log-residuals of one (class, fold) cell in the basis terms_of(D): M = Σ φ φᵀ,
// b = Σ r φ, s = Σ r², n voxels (unweighted).
struct Cell {
  Eigen::MatrixXd M;
  Eigen::VectorXd b;
  double s = 0;
  int64_t n = 0;
};

// The basis of degree D as products P_a(x) P_b(y) · P_c(z): the (a, b) pairs with a + b ≤ D and, per term,
// its pair and its c, so that moments can be summed along x per row, then along y per plane.
struct Separable {
  int D;
  std::vector<std::array<int, 3>> terms;
  std::vector<std::array<int, 2>> pairs;
  std::vector<int> pair_of_term, c_of_term;

  explicit Separable(int degree) : D(degree), terms(terms_of(degree)) {
    std::vector<std::vector<int>> index(static_cast<std::size_t>(D) + 1, std::vector<int>(static_cast<std::size_t>(D) + 1, -1));
    for (int b = 0; b <= D; ++b)
      for (int a = 0; a + b <= D; ++a) {
        index[std::size_t(a)][std::size_t(b)] = static_cast<int>(pairs.size());
        pairs.push_back({a, b});
      }
    for (const auto& t : terms) {
      pair_of_term.push_back(index[std::size_t(t[0])][std::size_t(t[1])]);
      c_of_term.push_back(t[2]);
    }
  }
};

// One thread part's sums: per cell the running x-moments of the current row and (a, b)-moments of the
// current plane, folded into the cell totals at the end of each row and plane.
struct Accumulator {
  const Separable& sep;
  std::vector<Cell> cells;
  std::vector<Eigen::MatrixXd> sx, sxy;
  std::vector<Eigen::VectorXd> rx, rxy;
  std::vector<uint8_t> in_row, in_plane;

  Accumulator(const Separable& s, int n_cells) : sep(s), cells(static_cast<std::size_t>(n_cells)) {
    const auto T = Eigen::Index(s.terms.size()), P = Eigen::Index(s.pairs.size()), A = Eigen::Index(s.D + 1);
    for (auto& c : cells) {
      c.M = Eigen::MatrixXd::Zero(T, T);
      c.b = Eigen::VectorXd::Zero(T);
    }
    sx.assign(cells.size(), Eigen::MatrixXd::Zero(A, A));
    rx.assign(cells.size(), Eigen::VectorXd::Zero(A));
    sxy.assign(cells.size(), Eigen::MatrixXd::Zero(P, P));
    rxy.assign(cells.size(), Eigen::VectorXd::Zero(P));
    in_row.assign(cells.size(), 0);
    in_plane.assign(cells.size(), 0);
  }

  void add(std::size_t cell, const Tables& tab, int64_t x, double r) {
    Eigen::MatrixXd& m = sx[cell];
    for (int a = 0; a <= sep.D; ++a) {
      const double pa = tab.px[std::size_t(a)][std::size_t(x)];
      rx[cell][a] += r * pa;
      for (int q = 0; q <= a; ++q) m(a, q) += pa * tab.px[std::size_t(q)][std::size_t(x)];
    }
    cells[cell].s += r * r;
    ++cells[cell].n;
    in_row[cell] = 1;
  }

  void end_row(const Tables& tab, int64_t y) {
    for (std::size_t c = 0; c < cells.size(); ++c) {
      if (!in_row[c]) continue;
      const auto& P = sep.pairs;
      for (std::size_t p = 0; p < P.size(); ++p) {
        const double yp = tab.py[std::size_t(P[p][1])][std::size_t(y)];
        rxy[c][Eigen::Index(p)] += rx[c][P[p][0]] * yp;
        for (std::size_t q = 0; q <= p; ++q) {
          const int a = std::max(P[p][0], P[q][0]), a2 = std::min(P[p][0], P[q][0]);
          sxy[c](Eigen::Index(p), Eigen::Index(q)) += sx[c](a, a2) * yp * tab.py[std::size_t(P[q][1])][std::size_t(y)];
        }
      }
      sx[c].setZero();
      rx[c].setZero();
      in_row[c] = 0;
      in_plane[c] = 1;
    }
  }

  void end_plane(const Tables& tab, int64_t z) {
    const std::size_t T = sep.terms.size();
    for (std::size_t c = 0; c < cells.size(); ++c) {
      if (!in_plane[c]) continue;
      for (std::size_t t = 0; t < T; ++t) {
        const int pt = sep.pair_of_term[t];
        const double zt = tab.pz[std::size_t(sep.c_of_term[t])][std::size_t(z)];
        cells[c].b[Eigen::Index(t)] += rxy[c][pt] * zt;
        for (std::size_t u = 0; u <= t; ++u) {
          const int pu = sep.pair_of_term[u];
          const double v = pt >= pu ? sxy[c](pt, pu) : sxy[c](pu, pt);
          cells[c].M(Eigen::Index(t), Eigen::Index(u)) += v * zt * tab.pz[std::size_t(sep.c_of_term[u])][std::size_t(z)];
        }
      }
      sxy[c].setZero();
      rxy[c].setZero();
      in_plane[c] = 0;
    }
  }
};

// The cell moments of every fitted voxel (class k, fold of its checkerboard cube: cell k · 2 + fold).
std::vector<Cell> accumulate(const Residuals& res, const BiasField& prev, const Separable& sep, int block, int threads) {
  const Grid& g = res.grid;
  const int64_t nx = g.dims[0], ny = g.dims[1], nz = g.dims[2], s = std::max(1, res.p.subsample);
  const int64_t zs = (nz + s - 1) / s;
  const int n_cells = static_cast<int>(res.use.size()) * kFolds;
  // Sums by fixed chunks of subsampled slices merged in order: the same for any thread count.
  struct Part {
    std::unique_ptr<Accumulator> acc;
  };
  std::vector<Cell> total;
  core::detail::with_threads(threads, [&] {
    core::detail::for_fixed_chunks<Part>(
        static_cast<std::size_t>(zs), 4,
        [&](std::size_t zb, std::size_t ze, Part& part) {
          part.acc = std::make_unique<Accumulator>(sep, n_cells);
          Accumulator& acc = *part.acc;
          std::vector<double> prow;
          for (auto zi = static_cast<int64_t>(zb); zi < static_cast<int64_t>(ze); ++zi) {
            const int64_t z = zi * s;
            for (int64_t y = 0; y < ny; y += s) {
              row_coefficients(prev, res.tab, y, z, prow);
              for (int64_t x = 0; x < nx; x += s) {
                double r;
                std::size_t k;
                if (!res(x, y, z, prow, &r, &k)) continue;
                const auto fold = std::size_t((x / block + y / block + z / block) & 1);
                acc.add(k * kFolds + fold, res.tab, x, r);
              }
              acc.end_row(res.tab, y);
            }
            acc.end_plane(res.tab, z);
          }
        },
        [&](Part& part) {
          if (total.empty()) {
            total = std::move(part.acc->cells);
            return;
          }
          for (std::size_t c = 0; c < total.size(); ++c) {
            total[c].M += part.acc->cells[c].M;
            total[c].b += part.acc->cells[c].b;
            total[c].s += part.acc->cells[c].s;
            total[c].n += part.acc->cells[c].n;
          }
          part.acc.reset();
        });
  });
  if (total.empty()) total = Accumulator(sep, n_cells).cells;
  for (auto& c : total) c.M = c.M.selfadjointView<Eigen::Lower>();
  return total;
}

// A cell's moments for the non-constant terms `idx`, centred on the cell's own mean (the free class offset
// eliminated): C = M_II − m mᵀ / n, d = b_I − m b_0 / n, with m = M_I0. A field a then lowers the cell's
// offset-refitted squared residual by 2 a·d − aᵀ C a.
struct Centred {
  Eigen::MatrixXd C;
  Eigen::VectorXd d;
  double n = 0;
};

Centred centre(const Cell& c, const std::vector<int>& idx) {
  const auto p = Eigen::Index(idx.size());
  Centred out{Eigen::MatrixXd::Zero(p, p), Eigen::VectorXd::Zero(p), double(c.n)};
  if (c.n == 0) return out;
  for (Eigen::Index i = 0; i < p; ++i) {
    const double mi = c.M(idx[std::size_t(i)], 0);
    out.d[i] = c.b[idx[std::size_t(i)]] - mi * c.b[0] / out.n;
    for (Eigen::Index j = 0; j < p; ++j) out.C(i, j) = c.M(idx[std::size_t(i)], idx[std::size_t(j)]) - mi * c.M(idx[std::size_t(j)], 0) / out.n;
  }
  return out;
}

double gain(const Centred& c, const Eigen::VectorXd& a) { return 2.0 * a.dot(c.d) - a.dot(c.C * a); }

// The weighted least-squares field over the cells with use[cell] (weights w[cell]); empty when they hold
// fewer than 4 voxels per term.
Eigen::VectorXd fit_cells(const std::vector<Centred>& cc, const std::vector<double>& w, const std::vector<uint8_t>& use) {
  const Eigen::Index p = cc.empty() ? 0 : cc[0].d.size();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(p, p);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(p);
  double n = 0;
  for (std::size_t c = 0; c < cc.size(); ++c) {
    if (!use[c] || cc[c].n == 0) continue;
    A += w[c] * cc[c].C;
    rhs += w[c] * cc[c].d;
    n += cc[c].n;
  }
  if (p == 0 || n < 4.0 * double(p + 1)) return {};
  A.diagonal().array() += 1e-9 * std::max(A.diagonal().maxCoeff(), 1e-300);
  return A.ldlt().solve(rhs);
}

// The non-constant terms of degree ≤ d among terms_of(D).
std::vector<int> terms_up_to(const Separable& sep, int d) {
  std::vector<int> idx;
  for (std::size_t t = 0; t < sep.terms.size(); ++t) {
    const auto& q = sep.terms[t];
    if (q[0] + q[1] + q[2] >= 1 && q[0] + q[1] + q[2] <= d) idx.push_back(static_cast<int>(t));
  }
  return idx;
}

// Everything the selection needs from the cell moments.
struct Problem {
  const Separable& sep;
  std::vector<Cell> cells;
  int L = 0;
  std::vector<double> w;         // per cell: its class weight 1 / σ_k²
  std::vector<uint8_t> scored;   // per class: enough voxels in both folds for the cross-class test
  int classes_scored = 0;
  int64_t voxels = 0;
};

// Class weights from the residual variance about the max-degree fit with equal weights.
void class_weights(Problem& pr) {
  const std::vector<int> idx = terms_up_to(pr.sep, pr.sep.D);
  std::vector<Centred> cc;
  for (const auto& c : pr.cells) cc.push_back(centre(c, idx));
  std::vector<double> ones(cc.size(), 1.0);
  std::vector<uint8_t> all(cc.size(), 1);
  const Eigen::VectorXd a = fit_cells(cc, ones, all);
  pr.w.assign(pr.cells.size(), 1.0);
  for (int k = 0; k < pr.L; ++k) {
    double sse = 0, n = 0;
    for (int f = 0; f < kFolds; ++f) {
      const auto c = std::size_t(k * kFolds + f);
      if (pr.cells[c].n == 0) continue;
      const double sc = pr.cells[c].s - pr.cells[c].b[0] * pr.cells[c].b[0] / double(pr.cells[c].n);
      sse += sc - (a.size() ? gain(cc[c], a) : 0.0);
      n += double(pr.cells[c].n);
    }
    const double var = n > 1 ? std::max(sse / n, 1e-8) : 1.0;
    for (int f = 0; f < kFolds; ++f) pr.w[std::size_t(k * kFolds + f)] = 1.0 / var;
  }
}

// The two held-out gains of degree d (see the header), and the weighted no-field residual they are taken from.
void score(const Problem& pr, int d, BiasCandidate& out) {
  const std::vector<int> idx = terms_up_to(pr.sep, d);
  out.degree = d;
  out.terms = static_cast<int>(idx.size()) + 1;
  if (idx.empty()) return;
  std::vector<Centred> cc;
  for (const auto& c : pr.cells) cc.push_back(centre(c, idx));
  double base = 0;
  for (std::size_t c = 0; c < pr.cells.size(); ++c)
    if (pr.cells[c].n) base += pr.w[c] * (pr.cells[c].s - pr.cells[c].b[0] * pr.cells[c].b[0] / double(pr.cells[c].n));
  for (int f = 0; f < kFolds; ++f) {
    std::vector<uint8_t> train(cc.size(), 0);
    for (int k = 0; k < pr.L; ++k) train[std::size_t(k * kFolds + f)] = 1;
    const Eigen::VectorXd a = fit_cells(cc, pr.w, train);
    if (a.size())
      for (int k = 0; k < pr.L; ++k) {
        const auto c = std::size_t(k * kFolds + (1 - f));
        out.heldout_gain += pr.w[c] * gain(cc[c], a);
      }
    for (int j = 0; j < pr.L; ++j) {
      if (!pr.scored[std::size_t(j)]) continue;
      std::vector<uint8_t> others = train;
      others[std::size_t(j * kFolds + f)] = 0;
      const Eigen::VectorXd aj = fit_cells(cc, pr.w, others);
      const auto c = std::size_t(j * kFolds + (1 - f));
      if (aj.size()) out.cross_class_gain += pr.w[c] * gain(cc[c], aj);
    }
  }
  out.heldout_fraction = base > 0 ? out.heldout_gain / base : 0.0;
  out.cross_class_fraction = base > 0 ? out.cross_class_gain / base : 0.0;
}

// The fit of degree d to every cell as a BiasField in terms_of(d) order, normalised to a weighted mean
// log b of 0; *log_sd: its weighted SD.
BiasField field_of_degree(const Problem& pr, int d, double* log_sd) {
  BiasField out;
  *log_sd = 0;
  const std::vector<int> idx = terms_up_to(pr.sep, d);
  if (idx.empty()) return out;
  std::vector<Centred> cc;
  for (const auto& c : pr.cells) cc.push_back(centre(c, idx));
  const Eigen::VectorXd a = fit_cells(cc, pr.w, std::vector<uint8_t>(cc.size(), 1));
  if (!a.size()) return out;
  double W = 0, mean = 0, sq = 0;
  for (std::size_t c = 0; c < pr.cells.size(); ++c) {
    if (!pr.cells[c].n) continue;
    const Cell& m = pr.cells[c];
    Eigen::VectorXd m0(a.size());
    Eigen::MatrixXd MI(a.size(), a.size());
    for (Eigen::Index i = 0; i < a.size(); ++i) {
      m0[i] = m.M(idx[std::size_t(i)], 0);
      for (Eigen::Index j = 0; j < a.size(); ++j) MI(i, j) = m.M(idx[std::size_t(i)], idx[std::size_t(j)]);
    }
    W += pr.w[c] * double(m.n);
    mean += pr.w[c] * m0.dot(a);
    sq += pr.w[c] * a.dot(MI * a);
  }
  mean /= W;
  *log_sd = std::sqrt(std::max(0.0, sq / W - mean * mean));
  out.degree = d;
  out.terms = terms_of(d);
  out.coefficients.assign(out.terms.size(), 0.0);
  for (std::size_t t = 0; t < out.terms.size(); ++t) {
    const auto& q = out.terms[t];
    if (q[0] + q[1] + q[2] == 0) {
      out.coefficients[t] = -mean;
      continue;
    }
    for (std::size_t i = 0; i < idx.size(); ++i)
      if (pr.sep.terms[std::size_t(idx[i])] == q) out.coefficients[t] = a[Eigen::Index(i)];
  }
  out.log_sd = *log_sd;
  out.fitted_voxels = pr.voxels;
  return out;
}

// b ≡ 1 as a fitted field of degree 1, so that the band about it selects the voxels of a first fit.
BiasField unit_field() {
  BiasField f;
  f.degree = 1;
  f.terms = terms_of(1);
  f.coefficients.assign(f.terms.size(), 0.0);
  return f;
}

std::string describe(const BiasSelection& s, bool cross, int best_rejected) {
  char line[256];
  const char* what = cross                  ? "cross-class"
                     : s.classes_scored < 2 ? "spatial (one tissue class: a field and a one-tissue trend cannot be told apart)"
                                            : "spatial (trial fit)";
  if (s.degree > 0) {
    const BiasCandidate& c = s.candidates[std::size_t(s.degree)];
    std::snprintf(line, sizeof line, "degree %d: %s held-out gain %.0f voxels of noise (%.2f%% of the residual), penalty %.1f per term",
                  s.degree, what, cross ? c.cross_class_gain : c.heldout_gain,
                  100.0 * (cross ? c.cross_class_fraction : c.heldout_fraction), s.penalty);
  } else if (best_rejected > 0) {
    const BiasCandidate& c = s.candidates[std::size_t(best_rejected)];
    std::snprintf(line, sizeof line, "no field: the best %s held-out gain, %.0f voxels of noise at degree %d, is below its penalty %.0f",
                  what, cross ? c.cross_class_gain : c.heldout_gain, best_rejected, s.penalty * (c.terms - 1));
  } else {
    std::snprintf(line, sizeof line, "no field: no degree has a positive %s held-out gain", what);
  }
  return line;
}

}  // namespace

BiasSelection select_bias_field(const Grid& grid, IntensityView f, ClusterFlags inside,
                                std::span<const uint8_t> labels, std::span<const float> centroids,
                                const BiasField& previous, const BiasFieldParams& fit, const BiasSelectionParams& sel) {
  HEWMESH_ASSERT(sel.max_degree >= 1 && sel.max_degree <= 7 && sel.block >= 1, "bias selection parameters out of range");
  const BiasField prev = previous.fitted() ? previous : unit_field();
  const Separable sep(sel.max_degree);
  const Tables tab(grid, std::max(sel.max_degree, prev.degree));
  Residuals res(grid, f, inside, labels, centroids, fit, tab, true);
  res.measure_classes(prev);
  Problem pr{sep, accumulate(res, prev, sep, sel.block, core::detail::resolve_threads(fit.threads)),
             static_cast<int>(centroids.size())};
  pr.scored.assign(std::size_t(pr.L), 0);
  for (int k = 0; k < pr.L; ++k) {
    const int64_t n0 = pr.cells[std::size_t(k * kFolds)].n, n1 = pr.cells[std::size_t(k * kFolds + 1)].n;
    pr.voxels += n0 + n1;
    pr.scored[std::size_t(k)] = n0 >= sel.min_class_voxels && n1 >= sel.min_class_voxels;
    pr.classes_scored += pr.scored[std::size_t(k)];
  }
  class_weights(pr);
  BiasSelection out;
  out.classes_scored = pr.classes_scored;
  out.scored_voxels = pr.voxels;
  out.penalty = sel.penalty >= 0 ? sel.penalty : std::log(std::max<double>(2.0, double(pr.voxels)));
  const bool cross = sel.cross_class && pr.classes_scored >= 2;
  double best = 0;
  int best_rejected = 0;
  double best_rejected_gain = 0;
  for (int d = 0; d <= sel.max_degree; ++d) {
    BiasCandidate c;
    score(pr, d, c);
    field_of_degree(pr, d, &c.log_sd);
    out.candidates.push_back(c);
    if (d == 0 || !(c.heldout_gain > 0)) continue;
    const double g = cross ? c.cross_class_gain : c.heldout_gain;
    const double s = g - out.penalty * (c.terms - 1);
    if (s > best) {
      best = s;
      out.degree = d;
    } else if (g > best_rejected_gain) {
      best_rejected_gain = g;
      best_rejected = d;
    }
  }
  double sd = 0;
  if (out.degree > 0) {
    out.field = field_of_degree(pr, out.degree, &sd);
    out.field.refined = previous.fitted();
  }
  out.reason = describe(out, cross, best_rejected);
  return out;
}

}  // namespace hewmesh::segment
