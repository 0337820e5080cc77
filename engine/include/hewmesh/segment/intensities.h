// The per-voxel intensities of the segmentation (CvtInput::f, the bias-corrected g), stored as 16-bit
// codes: value_i = float(code_i) · step, step = max / 65535 for values in [0, max].
//
// Two bytes per voxel instead of a float's four: a large volume's segmentation holds two of these (f and
// g) and their codes are what bounds its memory (issue 23: ≤ 8 bytes per voxel for 8-bit input). The
// rounding error, at most step / 2 (7.6e-6 of the intensity range for f), is three orders of magnitude
// below the noise of any scan we have measured (σ̂ ≥ 0.01 of the range). A uint8 or uint16 image keeps
// its distinct values distinct (2^16 codes). Every reader, the CPU steps, the bias fit and the GPU
// upload, decodes the same way, so the devices see the same floats.
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace hewmesh::segment {

// A read-only view of n coded intensities; cheap to copy, valid while its store lives unchanged.
class IntensityView {
 public:
  IntensityView() = default;
  IntensityView(const uint16_t* codes, std::size_t n, float step) : codes_(codes), n_(n), step_(step) {}
  float operator[](std::size_t i) const { return float(codes_[i]) * step_; }
  std::size_t size() const { return n_; }
  bool empty() const { return n_ == 0; }
  float step() const { return step_; }
  std::span<const uint16_t> codes() const { return {codes_, n_}; }

 private:
  const uint16_t* codes_ = nullptr;
  std::size_t n_ = 0;
  float step_ = 1.0f;
};

class Intensities {
 public:
  static constexpr uint32_t kMaxCode = 65535;

  Intensities() = default;
  // n zeros, for values in [0, max] (max > 0 and finite; a larger value written is clamped to max).
  Intensities(std::size_t n, double max);

  // The code of v: round(v / step) (halves up) clamped to [0, 65535] (NaN: 0).
  uint16_t encode(double v) const {
    const double q = v * inv_step_ + 0.5;
    if (!(q >= 1.0)) return 0;
    return q >= double(kMaxCode) ? uint16_t(kMaxCode) : static_cast<uint16_t>(q);
  }
  void set(std::size_t i, double v) { codes_[i] = encode(v); }
  float operator[](std::size_t i) const { return float(codes_[i]) * step_; }
  std::size_t size() const { return codes_.size(); }
  bool empty() const { return codes_.empty(); }
  float step() const { return step_; }
  std::span<uint16_t> codes() { return codes_; }
  std::span<const uint16_t> codes() const { return codes_; }
  IntensityView view() const { return {codes_.data(), codes_.size(), step_}; }
  operator IntensityView() const { return view(); }  // NOLINT: a store is read through its view
  bool operator==(const Intensities& o) const { return step_ == o.step_ && codes_ == o.codes_; }
  // Frees the codes (size 0 after), not only the size.
  void release() { std::vector<uint16_t>().swap(codes_); }

 private:
  std::vector<uint16_t> codes_;
  float step_ = 1.0f / 65535;
  double inv_step_ = 65535.0;
};

// `values` coded for the range [0, max] (max > 0 and finite).
Intensities encode_intensities(std::span<const float> values, double max);

// The decoded values, n floats (for a device upload or a test).
std::vector<float> decode_intensities(IntensityView v);

}  // namespace hewmesh::segment
