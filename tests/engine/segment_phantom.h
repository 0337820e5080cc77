// Generated test volumes for the segmentation tests: a zero background, nested/overlapping blobs of three
// tissue classes with known intensities, Gaussian noise and an optional smooth multiplicative bias field.
#pragma once
#include <hewmesh/volume.h>

#include <cmath>
#include <cstdint>
#include <random>

namespace hewmesh::test {

struct Phantom {
  Volume image;
  LabelVolume truth;  // 0 background, 1..3 classes with ascending intensity
};

// n³ voxels. Class intensities 0, 0.3, 0.6, 0.9 (× 100); noise sigma in the same units; bias: peak-to-peak
// fraction of a linear-plus-quadratic multiplicative field (0.4 = 1 ± 20%).
inline Phantom make_phantom(int n, double sigma, double bias = 0.0, uint32_t seed = 7) {
  Phantom p;
  Grid g = Grid::axis_aligned({n, n, n}, {1, 1, 1});
  p.image = Volume(g);
  p.truth = LabelVolume(g);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  const double c = (n - 1) / 2.0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double dx = (x - c) / n, dy = (y - c) / n, dz = (z - c) / n;
        const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
        // A ball (class 1 shell) holding class 2 and a class-3 core shifted off-centre, plus a class-3 rod.
        uint16_t l = 0;
        if (r < 0.42) l = 1;
        if (r < 0.34) l = 2;
        const double ex = dx - 0.06, ey = dy + 0.04;
        if (std::sqrt(ex * ex + ey * ey + dz * dz) < 0.18) l = 3;
        if (r < 0.34 && std::abs(dx + 0.15) < 0.05 && std::abs(dy) < 0.05) l = 3;
        const double mean = 30.0 * l;
        const double field = 1.0 + bias * (0.5 * (dx + dy) + 0.5 * (dz * dz * 4 - 0.33));
        p.truth.at(x, y, z) = l;
        // Background stays exactly 0, as in skull-stripped MRI (the benchmark protocol's masked images).
        p.image.at(x, y, z) = l == 0 ? 0.0f : static_cast<float>(mean * field + noise(rng));
      }
  return p;
}

}  // namespace hewmesh::test
