// The synthetic T1-like brain (brain_phantom.h): its tissues and intensities from per-axis terms (the fold,
// field and ellipsoid functions are sums of products of one-axis functions, tabulated once per chunk),
// written chunk by chunk and scored chunk by chunk.
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/error.h>
#include <hewmesh/segment/brain_phantom.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <iterator>
#include <numbers>
#include <string>
#include <vector>

namespace hewmesh::segment {

namespace {

constexpr double kBrainRadius[3] = {0.80, 0.92, 0.78};  // the brain ellipsoid's semi-axes, normalised frame
constexpr double kFoldFrequency = 16, kFoldAmplitude = 0.07;
constexpr double kFoldCosPhase[3] = {1.1, 2.3, 0.5}, kFoldSinPhase[3] = {0.3, 0.9, 1.7};  // h = c_x s_y + c_y s_z + c_z s_x
constexpr double kPial = 0.92, kWhite = 0.80;  // ρ thresholds: CSF beyond kPial, GM beyond kWhite, WM inside
// Field p = 0.6 Π_a cos(w1_a u_a + φ1_a) + 0.4 Π_a cos(w2_a u_a + φ2_a); a zero frequency and phase give 1.
constexpr double kInuFreq1[3] = {1.4, 0.0, 0.9}, kInuPhase1[3] = {0.4, 0.0, -0.3};
constexpr double kInuFreq2[3] = {0.7, 1.2, 0.0}, kInuPhase2[3] = {0.2, -1.0, 0.0};
constexpr double kMean[brain_tissue_count] = {8, 48, 108, 160};  // background, CSF, GM, WM

struct Ellipsoid {
  double centre[3], radius[3];
};
// Two lateral ventricles and a third between them, inside the white matter.
constexpr Ellipsoid kVentricles[] = {
    {{-0.16, 0.02, 0.14}, {0.09, 0.34, 0.11}}, {{0.16, 0.02, 0.14}, {0.09, 0.34, 0.11}}, {{0.0, -0.02, 0.0}, {0.035, 0.20, 0.12}}};

// One axis's terms over the voxels [begin, end) of that axis.
struct AxisTerms {
  std::vector<double> u, q, fold_cos, fold_sin, inu1, inu2;
};

AxisTerms axis_terms(const BrainPhantomParams& p, int a, int64_t begin, int64_t end) {
  AxisTerms t;
  const double n = static_cast<double>(p.dims[static_cast<std::size_t>(a)]);
  for (int64_t i = begin; i < end; ++i) {
    const double u = (static_cast<double>(i) - 0.5 * (n - 1)) / (0.5 * n);
    const double s = u / kBrainRadius[a];
    t.u.push_back(u);
    t.q.push_back(s * s);
    t.fold_cos.push_back(std::cos(kFoldFrequency * u + kFoldCosPhase[a]));
    t.fold_sin.push_back(std::sin(kFoldFrequency * u + kFoldSinPhase[a]));
    t.inu1.push_back(std::cos(kInuFreq1[a] * u + kInuPhase1[a]));
    t.inu2.push_back(std::cos(kInuFreq2[a] * u + kInuPhase2[a]));
  }
  return t;
}

// The fraction of a one-voxel ramp of width w centred on the threshold t that lies below v: 0 well below
// t, ½ at t, 1 well above (partial volume across a boundary).
double ramp(double v, double t, double w) { return std::clamp((v - t) / w + 0.5, 0.0, 1.0); }

// One voxel: its true tissue (the one at its centre) and its mean intensity before the field and the
// noise, the tissues' intensities mixed over about one voxel across each boundary.
struct Sample {
  BrainTissue tissue;
  double mean;
};

// The terms of a block's three axes; voxel (x, y, z) of the block is entry (x − begin[0], ...) of each.
struct BlockTerms {
  AxisTerms axis[3];
  double width = 0;                                           // one voxel in ρ and r
  double ventricle_width[std::size(kVentricles)] = {};        // one voxel in each ellipsoid's normalised radius
  BlockTerms(const BrainPhantomParams& p, const std::array<int64_t, 3>& begin, const std::array<int64_t, 3>& end) {
    for (int a = 0; a < 3; ++a) {
      const auto s = static_cast<std::size_t>(a);
      axis[a] = axis_terms(p, a, begin[s], end[s]);
      const double du = 2.0 / static_cast<double>(p.dims[s]);  // one voxel in u
      width = std::max(width, du / kBrainRadius[a]);
      for (std::size_t e = 0; e < std::size(kVentricles); ++e)
        ventricle_width[e] = std::max(ventricle_width[e], du / kVentricles[e].radius[a]);
    }
  }
  Sample sample(std::size_t i, std::size_t j, std::size_t k) const {
    const AxisTerms &X = axis[0], &Y = axis[1], &Z = axis[2];
    const double r = std::sqrt(X.q[i] + Y.q[j] + Z.q[k]);
    const double h = X.fold_cos[i] * Y.fold_sin[j] + Y.fold_cos[j] * Z.fold_sin[k] + Z.fold_cos[k] * X.fold_sin[i];
    const double rho = r + kFoldAmplitude * h;
    const auto mean = [](BrainTissue t) { return kMean[static_cast<int>(t)]; };
    Sample s{rho >= kPial ? BrainTissue::CSF : rho >= kWhite ? BrainTissue::GM : BrainTissue::WM, 0};
    s.mean = mean(BrainTissue::WM) + (mean(BrainTissue::GM) - mean(BrainTissue::WM)) * ramp(rho, kWhite, width) +
             (mean(BrainTissue::CSF) - mean(BrainTissue::GM)) * ramp(rho, kPial, width);
    for (std::size_t e = 0; e < std::size(kVentricles); ++e) {
      const Ellipsoid& v = kVentricles[e];
      const double dx = (X.u[i] - v.centre[0]) / v.radius[0], dy = (Y.u[j] - v.centre[1]) / v.radius[1], dz = (Z.u[k] - v.centre[2]) / v.radius[2];
      const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
      if (d < 1) s.tissue = BrainTissue::CSF;
      const double inside = 1 - ramp(d, 1, ventricle_width[e]);
      s.mean += (mean(BrainTissue::CSF) - s.mean) * inside;
    }
    if (r >= 1) s.tissue = BrainTissue::Background;
    s.mean += (mean(BrainTissue::Background) - s.mean) * ramp(r, 1, width);
    return s;
  }
  double field(double inu_percent, std::size_t i, std::size_t j, std::size_t k) const {
    const AxisTerms &X = axis[0], &Y = axis[1], &Z = axis[2];
    const double pu = 0.6 * X.inu1[i] * Y.inu1[j] * Z.inu1[k] + 0.4 * X.inu2[i] * Y.inu2[j] * Z.inu2[k];
    return 1 + inu_percent / 200 * pu;
  }
};

uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// A standard normal deviate for (key, counter): Box–Muller on two 53-bit uniforms of the hash.
double gaussian(uint64_t key, uint64_t counter) {
  const uint64_t a = splitmix64(key + counter), b = splitmix64(a);
  const double u1 = static_cast<double>((a >> 11) + 1) * 0x1p-53;  // (0, 1]
  const double u2 = static_cast<double>(b >> 11) * 0x1p-53;        // [0, 1)
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
}

// The phantom's voxels of block b as uint8; optionally adds the true tissue counts to `counts`.
void fill_block(const BrainPhantomParams& p, const io::VoxelBlock& b, int64_t* counts) {
  const BlockTerms t(p, b.begin, b.end);
  const uint64_t key = splitmix64(p.seed);
  const double sigma = p.noise_percent / 100 * kMean[static_cast<int>(BrainTissue::WM)];
  auto* out = reinterpret_cast<uint8_t*>(b.data.data());
  for (int64_t z = b.begin[2]; z < b.end[2]; ++z)
    for (int64_t y = b.begin[1]; y < b.end[1]; ++y) {
      const auto j = static_cast<std::size_t>(y - b.begin[1]), k = static_cast<std::size_t>(z - b.begin[2]);
      uint8_t* row = out + (z - b.begin[2]) * b.stride[2] + (y - b.begin[1]) * b.stride[1];
      const uint64_t row_index = static_cast<uint64_t>(p.dims[0] * (y + p.dims[1] * z));
      for (int64_t x = b.begin[0]; x < b.end[0]; ++x) {
        const auto i = static_cast<std::size_t>(x - b.begin[0]);
        const Sample s = t.sample(i, j, k);
        if (counts) ++counts[static_cast<int>(s.tissue)];
        const double v = s.mean * t.field(p.inu_percent, i, j, k) + sigma * gaussian(key, row_index + static_cast<uint64_t>(x));
        row[x - b.begin[0]] = static_cast<uint8_t>(std::clamp(std::round(v), 0.0, 255.0));
      }
    }
}

}  // namespace

void validate_brain_phantom(const BrainPhantomParams& p) {
  for (int64_t d : p.dims)
    if (d < 1) fail(ErrorKind::InvalidInput, "phantom dims must be >= 1 voxel on every axis");
  if (!(p.noise_percent >= 0) || !std::isfinite(p.noise_percent)) fail(ErrorKind::InvalidInput, "phantom noise must be >= 0 %");
  if (!(p.inu_percent >= 0 && p.inu_percent <= 100)) fail(ErrorKind::InvalidInput, "phantom non-uniformity must be in [0, 100] %");
}

BrainTissue brain_phantom_tissue(const BrainPhantomParams& p, int64_t x, int64_t y, int64_t z) {
  return BlockTerms(p, {x, y, z}, {x + 1, y + 1, z + 1}).sample(0, 0, 0).tissue;
}

uint8_t brain_phantom_intensity(const BrainPhantomParams& p, int64_t x, int64_t y, int64_t z) {
  std::byte value{};
  fill_block(p, io::VoxelBlock{{x, y, z}, {x + 1, y + 1, z + 1}, {1, 1, 1}, {&value, 1}}, nullptr);
  return static_cast<uint8_t>(value);
}

BrainPhantomReport write_brain_phantom(const BrainPhantomParams& p, const std::filesystem::path& store, const io::ZarrWriteOptions& opts) {
  validate_brain_phantom(p);
  const core::Stopwatch clock;
  std::array<std::atomic<int64_t>, brain_tissue_count> counts{};
  const Grid g = Grid::axis_aligned(p.dims, {1, 1, 1});
  io::write_ome_zarr_image_blocks(g, DataType::UInt8, [&](const io::VoxelBlock& b) {
    int64_t local[brain_tissue_count] = {};
    fill_block(p, b, local);
    for (int t = 0; t < brain_tissue_count; ++t) counts[static_cast<std::size_t>(t)] += local[t];
  }, store, opts);
  BrainPhantomReport r;
  r.voxels = g.voxel_count();
  for (int t = 0; t < brain_tissue_count; ++t) r.tissue_voxels[static_cast<std::size_t>(t)] = counts[static_cast<std::size_t>(t)];
  r.seconds = clock.seconds();
  return r;
}

BrainPhantomScore score_brain_phantom(const BrainPhantomParams& p, const io::ZarrArray& labels) {
  const auto& m = labels.meta();
  if (m.shape != std::vector<int64_t>{p.dims[2], p.dims[1], p.dims[0]})
    fail(ErrorKind::InvalidInput, labels.where(".zarray") + ": the label array's shape is not the phantom's dims");
  constexpr int other = brain_tissue_count;
  std::array<std::array<std::atomic<int64_t>, other + 1>, brain_tissue_count> confusion{};
  labels.read_all_chunks([&](std::span<const int64_t> chunk, std::span<const std::byte> data) {
    const io::ZarrBox box = labels.chunk_box(chunk);  // z, y, x
    const std::array<int64_t, 3> begin{box.begin[2], box.begin[1], box.begin[0]}, end{box.end[2], box.end[1], box.end[0]};
    std::vector<uint16_t> l(data.size() / m.item_size());
    io::convert_elements(m.type, data.data(), DataType::UInt16, l.data(), l.size());
    const BlockTerms t(p, begin, end);
    int64_t local[brain_tissue_count][other + 1] = {};
    for (int64_t z = begin[2]; z < end[2]; ++z)
      for (int64_t y = begin[1]; y < end[1]; ++y)
        for (int64_t x = begin[0]; x < end[0]; ++x) {
          const auto i = static_cast<std::size_t>(x - begin[0]), j = static_cast<std::size_t>(y - begin[1]), k = static_cast<std::size_t>(z - begin[2]);
          const uint16_t label = l[(k * static_cast<std::size_t>(m.chunks[1]) + j) * static_cast<std::size_t>(m.chunks[2]) + i];
          ++local[static_cast<int>(t.sample(i, j, k).tissue)][std::min<int>(label, other)];
        }
    for (int a = 0; a < brain_tissue_count; ++a)
      for (int b = 0; b <= other; ++b) confusion[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)] += local[a][b];
  });
  BrainPhantomScore s;
  for (int a = 0; a < brain_tissue_count; ++a)
    for (int b = 0; b <= other; ++b) {
      const int64_t n = confusion[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)];
      s.confusion[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)] = n;
      if (a == 0) continue;
      s.brain_voxels += n;
      if (a == b) s.matching += n;
    }
  s.sa = s.brain_voxels ? static_cast<double>(s.matching) / static_cast<double>(s.brain_voxels) : 0;
  return s;
}

}  // namespace hewmesh::segment
