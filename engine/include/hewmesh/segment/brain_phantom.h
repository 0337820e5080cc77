// A synthetic T1-like brain of any size, for measuring segmentation on volumes too large to hold twice:
// written as a uint8 OME-Zarr image chunk by chunk (never whole in memory), and scored chunk by chunk
// against its true tissues, which are a pure function of the voxel's position.
//
// Geometry, in the normalised frame u = (p − c) / (n / 2) per axis (p the voxel index, c = (n − 1) / 2,
// so the same brain at any size and stretched with anisotropic dims): the brain is the ellipsoid r < 1,
// r = |(u_x / 0.80, u_y / 0.92, u_z / 0.78)|, with no scalp or skull around it. A smooth fold function
// h(u) (three products of per-axis sines and cosines of 16 u, |h| ≤ 3) displaces the tissue boundaries:
// at ρ = r + 0.07 h, white matter is ρ < 0.80, the grey-matter ribbon 0.80 ≤ ρ < 0.92 (folded into gyri,
// with CSF down the sulci between them), CSF beyond it to r = 1; two lateral ventricles and a third
// between them (ellipsoids inside the white matter) are CSF too. A voxel's true tissue is the one at its
// centre.
// Intensities (0..255 before the field and noise): background 8, CSF 48, GM 108, WM 160 (T1 order, CSF
// dark, WM bright), mixed over a ramp about one voxel wide across each boundary (partial volume), times a
// multiplicative non-uniformity 1 + (inu / 200)·p(u) (p a sum of two products of per-axis cosines of the
// global frame, |p| ≤ 1, so inu is the field's peak-to-peak in %), plus Gaussian noise of σ = noise % of
// the WM intensity, rounded and clamped to [0, 255]. The noise comes from a counter-based hash
// (splitmix64 of the seed and the global voxel index, Box–Muller), so every voxel's value is the same
// whatever the chunk size or the order in which chunks are made.
#pragma once
#include <hewmesh/io/ome_zarr.h>
#include <hewmesh/io/zarr_store.h>

#include <array>
#include <cstdint>
#include <filesystem>

namespace hewmesh::segment {

// Tissues, numbered in intensity order (as segment_volume numbers its classes: 0 the darkest).
enum class BrainTissue : uint8_t { Background = 0, CSF = 1, GM = 2, WM = 3 };
inline constexpr int brain_tissue_count = 4;

struct BrainPhantomParams {
  std::array<int64_t, 3> dims{128, 128, 128};  // voxels x, y, z, each >= 1 (1 mm spacing)
  double noise_percent = 3;   // σ of the Gaussian noise, % of the WM intensity, >= 0
  double inu_percent = 20;    // peak-to-peak of the multiplicative non-uniformity, %, in [0, 100]
  uint64_t seed = 1;          // the noise's key
};

// Throws Error(InvalidInput) naming the parameter for a value outside its range.
void validate_brain_phantom(const BrainPhantomParams& p);

// The true tissue of voxel (x, y, z) (inside p.dims) and its stored intensity.
BrainTissue brain_phantom_tissue(const BrainPhantomParams& p, int64_t x, int64_t y, int64_t z);
uint8_t brain_phantom_intensity(const BrainPhantomParams& p, int64_t x, int64_t y, int64_t z);

struct BrainPhantomReport {
  int64_t voxels = 0;
  std::array<int64_t, brain_tissue_count> tissue_voxels{};  // true voxels per BrainTissue
  double seconds = 0;                                       // wall clock, generation and writing
};

// Writes the phantom as a uint8 OME-Zarr image (write_ome_zarr_image_blocks: level 0 only, opts' chunks,
// compressor and separator), chunks in parallel. Throws as validate_brain_phantom and the writer do.
BrainPhantomReport write_brain_phantom(const BrainPhantomParams& p, const std::filesystem::path& store,
                                       const io::ZarrWriteOptions& opts = {});

struct BrainPhantomScore {
  int64_t brain_voxels = 0;  // voxels whose true tissue is not background
  int64_t matching = 0;      // of those, the voxels whose label is their tissue's number
  double sa = 0;             // matching / brain_voxels (0 when there are none)
  // confusion[t][l]: voxels of true tissue t labelled l (labels above 3 are counted under 3 + 1 = "other").
  std::array<std::array<int64_t, brain_tissue_count + 1>, brain_tissue_count> confusion{};
};

// Scores a label array of p.dims (Zarr order z, y, x, any integer type) against the true tissues, chunk by
// chunk in parallel: label k is taken as the k-th darkest class, so it matches tissue k (segment_volume's
// labels with 4 classes and no mask). Throws Error(InvalidInput) when the array's shape is not p.dims, and
// what the chunk reader throws.
BrainPhantomScore score_brain_phantom(const BrainPhantomParams& p, const io::ZarrArray& labels);

}  // namespace hewmesh::segment
