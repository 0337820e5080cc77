#include <hewmesh/segment/pv_volumes.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

namespace hewmesh::segment {

namespace {

// The classes in centroid order, and the masked background among them (−1: none).
struct Chain {
  std::vector<int> classes;  // tissue classes, ascending centroid
  int background = -1;
};

Chain make_chain(const CvtInput& in, IntensityView g, std::span<const uint8_t> labels, std::span<const float> centroids) {
  const int L = static_cast<int>(centroids.size());
  std::vector<int> order(static_cast<std::size_t>(L));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return centroids[std::size_t(a)] < centroids[std::size_t(b)]; });
  const int darkest = order[0];
  int64_t n_dark = 0, n_min = 0;
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (in.inside[i] && labels[i] == darkest) {
      ++n_dark;
      n_min += g[i] == 0.0f;
    }
  Chain c;
  c.classes = order;
  if (n_dark > 0 && 2 * n_min >= n_dark) {
    c.background = darkest;
    c.classes.erase(c.classes.begin());
  }
  return c;
}

// Noise-free intensities s_j with the fraction of each chain class at each (rows: positions).
struct Positions {
  std::vector<double> s;
  std::vector<std::vector<double>> frac;  // [position][chain index]; empty for the search grid
};

// Stage 1's grid: uniform over [lo, hi] in steps of σ / 2, no fractions.
Positions search_grid(double lo, double hi, double sigma) {
  Positions P;
  for (double s = lo; s <= hi; s += 0.5 * sigma) P.s.push_back(s);
  return P;
}

// Stage 2's grid on the chain of pure intensities c: every c_k exactly, `per_pair` − 1 mixtures between
// each two, and tails below c_1 and above c_m (pure, in steps of σ / 2) down to lo and up to hi.
Positions chain_grid(const std::vector<double>& c, double lo, double hi, double sigma, int per_pair) {
  const std::size_t m = c.size();
  Positions P;
  auto add = [&](double s, std::size_t j, double a) {  // a: fraction of class j + 1
    P.s.push_back(s);
    std::vector<double> f(m, 0.0);
    f[j] = 1 - a;
    if (a > 0) f[j + 1] = a;
    P.frac.push_back(std::move(f));
  };
  for (double s = c[0] - 0.5 * sigma * std::ceil((c[0] - lo) / (0.5 * sigma)); s < c[0]; s += 0.5 * sigma) add(s, 0, 0);
  for (std::size_t j = 0; j + 1 < m; ++j)
    for (int q = 0; q < per_pair; ++q) add(c[j] + (c[j + 1] - c[j]) * q / per_pair, j, double(q) / per_pair);
  add(c[m - 1], m - 1, 0);
  for (double s = c[m - 1] + 0.5 * sigma; s <= hi + 0.25 * sigma; s += 0.5 * sigma) add(s, m - 1, 0);
  return P;
}

// The pure intensity of each chain class: the mode of the deconvolved distribution (3-point smoothed,
// refined between grid positions by a parabola) within a third of the gaps around its generator. The
// generators sit where partial volume pulls them; the deconvolved peaks sit at the pure tissue.
std::vector<double> pure_intensities(const std::vector<double>& c, const Positions& P, const std::vector<double>& pi) {
  std::vector<double> out(c);
  const std::size_t J = P.s.size();
  auto smooth = [&](std::size_t j) { return pi[j] + (j > 0 ? pi[j - 1] : 0.0) + (j + 1 < J ? pi[j + 1] : 0.0); };
  for (std::size_t k = 0; k < c.size(); ++k) {
    const double lo = k > 0 ? c[k] - (c[k] - c[k - 1]) / 3 : -1e300, hi = k + 1 < c.size() ? c[k] + (c[k + 1] - c[k]) / 3 : 1e300;
    std::size_t at = J;
    for (std::size_t j = 0; j < J; ++j)
      if (P.s[j] >= lo && P.s[j] <= hi && (at == J || smooth(j) > smooth(at))) at = j;
    if (at == J) continue;
    out[k] = P.s[at];
    if (at == 0 || at + 1 == J) continue;
    const double a = smooth(at - 1), b = smooth(at), d = smooth(at + 1), den = a - 2 * b + d;
    if (den < 0) out[k] += 0.5 * (a - d) / den * (P.s[at + 1] - P.s[at]);
  }
  return out;
}

// Nonparametric ML mixture weights over the positions for histogram h (bin centres x), Gaussian noise σ:
// EM from the histogram itself (interpolated at the positions, already close to the answer), accelerated
// by squared extrapolation (SQUAREM, Varadhan & Roland 2008; EM alone converges sublinearly here, and the
// mass it has not yet moved back onto the pure intensities would count as mixtures). `iterations` EM
// steps in all.
std::vector<double> mixture_weights(const std::vector<double>& x, const std::vector<double>& h, const Positions& P,
                                    double sigma, int iterations) {
  const std::size_t B = x.size(), J = P.s.size();
  std::vector<double> lik(B * J), pi(J), post(J);
  const double hmax = *std::max_element(h.begin(), h.end()), w = x.size() > 1 ? x[1] - x[0] : 1.0;
  for (std::size_t j = 0; j < J; ++j) {
    double sum = 0;
    for (std::size_t b = 0; b < B; ++b) {
      const double z = (x[b] - P.s[j]) / sigma;
      sum += lik[b * J + j] = std::exp(-0.5 * z * z);
    }
    for (std::size_t b = 0; b < B; ++b) lik[b * J + j] = sum > 0 ? lik[b * J + j] / sum : 0.0;
    const auto b = std::size_t(std::clamp((P.s[j] - x[0]) / w + 0.5, 0.0, double(B - 1)));
    pi[j] = h[b] + 1e-3 * hmax;
  }
  const double N = std::accumulate(h.begin(), h.end(), 0.0), Z = std::accumulate(pi.begin(), pi.end(), 0.0);
  for (double& v : pi) v /= Z;
  auto em = [&](const std::vector<double>& in) {  // one EM step
    std::vector<double> out(J, 0.0);
    for (std::size_t b = 0; b < B; ++b) {
      if (h[b] == 0) continue;
      double z = 0;
      for (std::size_t j = 0; j < J; ++j) z += post[j] = in[j] * lik[b * J + j];
      if (!(z > 0)) continue;
      for (std::size_t j = 0; j < J; ++j) out[j] += h[b] * post[j] / z;
    }
    for (double& v : out) v /= N;
    return out;
  };
  for (int it = 0; it + 3 <= iterations; it += 3) {
    const std::vector<double> p1 = em(pi), p2 = em(p1);
    double rr = 0, vv = 0;
    for (std::size_t j = 0; j < J; ++j) {
      const double r = p1[j] - pi[j], v = p2[j] - 2 * p1[j] + pi[j];
      rr += r * r;
      vv += v * v;
    }
    if (!(vv > 0)) {
      pi = p2;
      break;
    }
    const double a = std::min(-1.0, -std::sqrt(rr / vv));  // the step length; −1 is plain EM twice
    std::vector<double> q(J);
    double sum = 0;
    for (std::size_t j = 0; j < J; ++j) {
      const double r = p1[j] - pi[j], v = p2[j] - 2 * p1[j] + pi[j];
      sum += q[j] = std::max(0.0, pi[j] - 2 * a * r + a * a * v);
    }
    for (double& v : q) v /= sum;
    pi = em(q);  // a stabilising EM step from the extrapolated point
  }
  return pi;
}

}  // namespace

PvVolumes estimate_pv_volumes(const CvtInput& in, IntensityView g, std::span<const uint8_t> labels,
                              std::span<const float> centroids, double sigma, const PvVolumeParams& p) {
  const int L = static_cast<int>(centroids.size());
  PvVolumes out;
  out.voxels.assign(std::size_t(L), 0.0);
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (in.inside[i]) out.voxels[labels[i]] += 1;
  const Chain chain = make_chain(in, g, labels, centroids);
  out.background = chain.background;
  std::vector<double> c;
  for (int k : chain.classes) c.push_back(centroids[std::size_t(k)]);
  for (std::size_t j = 0; j + 1 < c.size(); ++j)
    if (!(c[j + 1] > c[j])) return out;
  if (c.size() < 2 || !(sigma > 0)) return out;
  auto in_chain = [&](std::size_t i) { return in.inside[i] && int(labels[i]) != chain.background; };
  double lo = 1e300, hi = -1e300;
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (in_chain(i)) {
      lo = std::min(lo, double(g[i]));
      hi = std::max(hi, double(g[i]));
      ++out.chain_voxels;
    }
  if (!(hi > lo)) return out;
  const int B = std::max(16, p.bins);
  const double w = (hi - lo) / B;
  std::vector<double> x(static_cast<std::size_t>(B)), h(static_cast<std::size_t>(B), 0.0);
  for (int b = 0; b < B; ++b) x[std::size_t(b)] = lo + (b + 0.5) * w;
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (in_chain(i)) h[std::size_t(std::clamp(int((g[i] - lo) / w), 0, B - 1))] += 1;
  // Stage 1: the pure intensities, from a deconvolution on a uniform grid.
  const std::vector<double> pure =
      pure_intensities(c, search_grid(lo, hi, sigma), mixture_weights(x, h, search_grid(lo, hi, sigma), sigma, p.search_iterations));
  for (std::size_t j = 0; j + 1 < pure.size(); ++j)
    if (!(pure[j + 1] > pure[j])) return out;
  // Stage 2: the deconvolution on the chain through them (a pure tissue then sits on one position).
  const Positions P = chain_grid(pure, lo, hi, sigma, std::max(2, p.positions_per_pair));
  const std::vector<double> pi = mixture_weights(x, h, P, sigma, std::max(1, p.iterations));
  for (int k : chain.classes) out.voxels[std::size_t(k)] = 0.0;
  for (std::size_t j = 0; j < P.s.size(); ++j)
    for (std::size_t q = 0; q < c.size(); ++q) out.voxels[std::size_t(chain.classes[q])] += double(out.chain_voxels) * pi[j] * P.frac[j][q];
  out.pure.assign(std::size_t(L), 0.0);
  for (std::size_t q = 0; q < c.size(); ++q) out.pure[std::size_t(chain.classes[q])] = pure[q];
  out.estimated = true;
  return out;
}

}  // namespace hewmesh::segment
