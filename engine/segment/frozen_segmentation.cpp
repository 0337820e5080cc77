#include <hewmesh/error.h>
#include <hewmesh/segment/cvt_assign.h>
#include <hewmesh/segment/frozen_segmentation.h>
#include <hewmesh/segment/merge_segments.h>
#include <hewmesh/segment/noise_filter.h>
#include <hewmesh/segment/ring_counts.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "../core/parallel.h"
#include "bias_basis.h"

namespace hewmesh::segment {

namespace {

[[noreturn]] void bad(const std::string& what) { fail(ErrorKind::InvalidInput, "frozen segmentation: " + what); }

// P[a][x] for a ≤ deg at the global indices origin .. origin + n − 1 of an axis of the frame `extent`.
std::vector<std::vector<double>> frame_axis_table(int64_t origin, int64_t n, double extent, int deg) {
  std::vector<std::vector<double>> P(static_cast<std::size_t>(deg) + 1, std::vector<double>(static_cast<std::size_t>(n)));
  double v[8];
  for (int64_t x = 0; x < n; ++x) {
    const double t = 2.0 * double(origin + x) / extent - 1.0;
    detail::legendre(t, deg, v);
    for (int a = 0; a <= deg; ++a) P[static_cast<std::size_t>(a)][static_cast<std::size_t>(x)] = v[a];
  }
  return P;
}

// g = f / b on the block, b from the frozen field at global coordinates, coded over [0, g_max]; g = f
// where f = 0 (and a voxel above 0 stays above it), as correct_bias does.
Intensities frozen_g(const CvtInput& in, const std::array<int64_t, 3>& origin, const FrozenSegmentation& fz, int threads) {
  const int64_t nx = in.grid.dims[0], ny = in.grid.dims[1], nz = in.grid.dims[2];
  const BiasField& field = fz.field;
  detail::Tables tab(in.grid, 0);
  tab.px = frame_axis_table(origin[0], nx, fz.extent[0], field.degree);
  tab.py = frame_axis_table(origin[1], ny, fz.extent[1], field.degree);
  tab.pz = frame_axis_table(origin[2], nz, fz.extent[2], field.degree);
  Intensities g(in.f.size(), fz.g_max);
  const IntensityView f = in.f.view();
  const std::span<const uint16_t> code = f.codes();
  core::detail::parallel_ranges(nz, threads, [&](int64_t z0, int64_t z1, int) {
    std::vector<double> r, row;
    for (int64_t z = z0; z < z1; ++z)
      for (int64_t y = 0; y < ny; ++y) {
        detail::row_coefficients(field, tab, y, z, r);
        detail::eval_row_all(r, tab, nx, row);
        for (int64_t x = 0; x < nx; ++x) {
          const auto i = static_cast<std::size_t>(x + nx * (y + ny * z));
          if (code[i] == 0) continue;  // g = f = 0
          g.codes()[i] = std::max<uint16_t>(1, g.encode(double(f[i]) / std::exp(row[static_cast<std::size_t>(x)])));
        }
      }
  });
  return g;
}

}  // namespace

void validate_frozen(const FrozenSegmentation& fz) {
  const int L = fz.classes();
  if (L < 2 || L > static_cast<int>(kMarkedClasses))
    bad("classes must be in [2, " + std::to_string(kMarkedClasses) + "], got " + std::to_string(L));
  if (fz.omega < 1 || fz.omega > 10) bad("omega must be in [1, 10], got " + std::to_string(fz.omega));
  if (!(fz.hi > fz.lo) || !std::isfinite(fz.lo) || !std::isfinite(fz.hi)) bad("the intensity range must be finite with hi > lo");
  if (!(fz.filter_weight >= 0 && fz.filter_weight <= 1)) bad("the filter weight must be in [0, 1]");
  if (!(fz.lambda >= 0) || !std::isfinite(fz.lambda)) bad("lambda must be finite and >= 0");
  for (std::size_t k = 0; k < fz.centroids.size(); ++k)
    if (!std::isfinite(fz.centroids[k]) || (k > 0 && fz.centroids[k] < fz.centroids[k - 1]))
      bad("the generators must be finite and ascending");
  if (!fz.offsets.empty() && static_cast<int>(fz.offsets.size()) != L) bad("offsets must be empty or one per class");
  for (const float b : fz.offsets)
    if (!std::isfinite(b)) bad("offsets must be finite");
  if (fz.field.fitted() && (fz.field.coefficients.size() != fz.field.terms.size() || fz.field.degree < 1 || fz.field.degree > 7))
    bad("the bias field's terms and coefficients do not match");
  for (const double e : fz.extent)
    if (!(e > 0) || !std::isfinite(e)) bad("the bias frame's extent must be > 0");
  if (!(fz.g_max > 0) || !std::isfinite(fz.g_max)) bad("g_max must be > 0");
  if (fz.sweeps < 0 || fz.sweeps > 100) bad("sweeps must be in [0, 100], got " + std::to_string(fz.sweeps));
}

int frozen_halo(const FrozenSegmentation& fz) {
  const bool rings = fz.method != SegmentMethod::KMeans;
  return (fz.filter_weight > 0 ? 1 : 0) + (rings ? fz.sweeps * fz.omega : 0);
}

FrozenSegmentation frozen_from_run(const SegmentResult& result, const Grid& sample, int stride, int sweeps) {
  const SegmentReport& r = result.report;
  const SegmentFinalState& s = result.final_state;
  if (stride < 1) bad("the sample stride must be >= 1");
  if (s.centroids.size() != static_cast<std::size_t>(r.classes) || r.classes < 2)
    bad("the run has no final generators");
  FrozenSegmentation fz;
  fz.method = r.method;
  fz.omega = r.omega;
  fz.lo = r.intensity_lo;
  fz.hi = r.intensity_hi;
  fz.filter_weight = r.noise_filter_weight;
  fz.lambda = r.lambda;
  // Class order → ascending generators (stable, as finish_segmentation ranks them).
  std::vector<int> order(s.centroids.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return s.centroids[std::size_t(a)] < s.centroids[std::size_t(b)]; });
  for (const int k : order) {
    fz.centroids.push_back(s.centroids[std::size_t(k)]);
    if (!s.offsets.empty()) fz.offsets.push_back(s.offsets[std::size_t(k)]);
  }
  fz.field = s.field;
  for (int a = 0; a < 3; ++a)
    fz.extent[std::size_t(a)] = sample.dims[std::size_t(a)] > 1 ? double(stride) * double(sample.dims[std::size_t(a)] - 1) : 1.0;
  fz.g_max = s.g_max;
  fz.sweeps = sweeps;
  validate_frozen(fz);
  return fz;
}

std::vector<uint8_t> segment_block_frozen(const Volume& image, const std::array<int64_t, 3>& origin,
                                          const FrozenSegmentation& fz, int threads,
                                          const std::array<std::array<int64_t, 3>, 2>* count_box,
                                          FrozenBlockReport* report) {
  validate_frozen(fz);
  threads = core::detail::resolve_threads(threads);
  const int64_t n = image.grid.voxel_count();
  if (n <= 0 || static_cast<int64_t>(image.data.size()) != n) bad("the block is empty or its data does not match its grid");
  // 1. f, scaled by the frozen range and clamped to [0, 1].
  CvtInput in;
  in.grid = image.grid;
  in.lo = fz.lo;
  in.hi = fz.hi;
  in.clustered = n;
  in.f = Intensities(static_cast<std::size_t>(n), 1.0);
  const double scale = 1.0 / (fz.hi - fz.lo);
  std::vector<int64_t> bad_voxels(static_cast<std::size_t>(threads), 0);
  core::detail::parallel_ranges(n, threads, [&](int64_t i0, int64_t i1, int part) {
    for (int64_t i = i0; i < i1; ++i) {
      const float v = image.data[static_cast<std::size_t>(i)];
      if (!std::isfinite(v)) {
        ++bad_voxels[static_cast<std::size_t>(part)];
        continue;
      }
      in.f.set(static_cast<std::size_t>(i), std::clamp((double(v) - fz.lo) * scale, 0.0, 1.0));
    }
  });
  if (const int64_t nb = std::accumulate(bad_voxels.begin(), bad_voxels.end(), int64_t{0}))
    bad("the block has " + std::to_string(nb) + " NaN/Inf voxels; expected finite intensities");
  // 2. The noise filter. 3. g.
  filter_intensities(in, fz.filter_weight, threads);
  Intensities g_store;
  if (fz.field.fitted()) g_store = frozen_g(in, origin, fz, threads);
  const IntensityView g = g_store.empty() ? in.f.view() : g_store.view();
  // 4. U_0 by intensity alone (offsets as the sweeps use them), 5. the sweeps.
  const std::vector<float> table = edge_weight_table(fz.lambda, static_cast<int>(ring_offsets(fz.omega).size()));
  std::vector<uint8_t> labels(static_cast<std::size_t>(n), 0);
  const std::span<const float> c(fz.centroids), beta(fz.offsets);
  cvt_assign_marked(in, g, nullptr, table, c, labels, threads, beta);
  clear_label_marks(labels, threads);
  if (fz.method == SegmentMethod::KMeans || fz.sweeps == 0) return labels;
  RingCounts counts(in.grid, in.inside, fz.classes(), fz.omega, threads);
  counts.recount(labels);
  const int64_t nx = in.grid.dims[0], ny = in.grid.dims[1];
  for (int s = 0; s < fz.sweeps; ++s) {
    cvt_assign_marked(in, g, &counts, table, c, labels, threads, beta);
    if (report && count_box) {
      const auto& b = *count_box;
      int64_t changed = 0;
      for (int64_t z = b[0][2]; z < b[1][2]; ++z)
        for (int64_t y = b[0][1]; y < b[1][1]; ++y)
          for (int64_t x = b[0][0]; x < b[1][0]; ++x) changed += labels[static_cast<std::size_t>(x + nx * (y + ny * z))] >= 16;
      report->changed.push_back(changed);
    }
    counts.apply_marked_changes(labels);
  }
  return labels;
}

LabelVolume segment_frozen(const Volume& image, const FrozenSegmentation& fz, int64_t min_voxels, int threads) {
  std::vector<uint8_t> labels = segment_block_frozen(image, {0, 0, 0}, fz, threads);
  if (min_voxels > 1) merge_small_segments(image.grid, labels, ClusterFlags{}, fz.classes(), min_voxels);
  LabelVolume out(image.grid, 0);
  std::copy(labels.begin(), labels.end(), out.data.begin());
  return out;
}

}  // namespace hewmesh::segment
