// A generated whole head for the head model's tests: nested ellipsoids WM, GM, CSF, skull and scalp,
// a face below the front of the skull holding an eye pair and an air cavity, as a T1 (intensities of
// the BrainWeb tissues, a smooth multiplicative field) or as a CT (Hounsfield units), blurred by a
// Gaussian of 1 mm and with Gaussian noise.
// 2 mm voxels, 96 x 110 x 96 (192 x 220 x 192 mm).
#pragma once
#include <hewmesh/segment/head_mask.h>
#include <hewmesh/segment/head_tissues.h>
#include <hewmesh/volume.h>

#include <cmath>
#include <cstdint>
#include <random>

namespace hewmesh::test {

struct HeadPhantom {
  Volume image;
  LabelVolume truth;  // head tissues (head_tissues.h)
};

// ct: Hounsfield units instead of T1 intensities; sigma: noise in image units; field: peak-to-peak
// fraction of the multiplicative field (T1 only).
inline HeadPhantom make_head_phantom(bool ct, double sigma, double field = 0.1, uint32_t seed = 5) {
  using namespace segment;
  const Grid g = Grid::axis_aligned({96, 110, 96}, {2, 2, 2});
  HeadPhantom p{Volume(g), LabelVolume(g)};
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma);
  // Ellipsoid "radius" of a point in mm for semi-axes scaled by s (1 on the WM's surface).
  const auto radius = [](double x, double y, double z, double s) {
    const double a = 55 * s, b = 68 * s, c = 50 * s;
    return std::sqrt(x * x / (a * a) + y * y / (b * b) + z * z / (c * c));
  };
  const auto ball = [](double x, double y, double z, double cx, double cy, double cz, double r) {
    return (x - cx) * (x - cx) + (y - cy) * (y - cy) + (z - cz) * (z - cz) < r * r;
  };
  for (int64_t k = 0; k < g.dims[2]; ++k)
    for (int64_t j = 0; j < g.dims[1]; ++j)
      for (int64_t i = 0; i < g.dims[0]; ++i) {
        // mm from the centre of the brain, which sits 20 mm above the grid's centre: y points to the face.
        const double x = 2.0 * i + 1 - 96, y = 2.0 * j + 1 - 110, z = 2.0 * k + 1 - 116;
        uint16_t l = kHeadBackground;
        if (radius(x, y, z, 1.46) < 1 || (y > 0 && z < -20 && radius(x, y, z + 25, 1.55) < 1)) l = kHeadScalp;
        if (radius(x, y, z, 1.34) < 1) l = kHeadSkull;
        if (radius(x, y, z, 1.2) < 1) l = kHeadCsf;
        if (radius(x, y, z, 1.1) < 1) l = kHeadGm;
        if (radius(x, y, z, 0.8) < 1) l = kHeadWm;
        if (ball(x, y, z, -31, 78, -50, 11) || ball(x, y, z, 31, 78, -50, 11)) l = kHeadEyes;
        if (ball(x, y, z, 0, 55, -80, 8)) l = kHeadAir;
        p.truth.at(i, j, k) = l;
        static constexpr double kT1[8] = {0, 130, 12, 45, 105, 145, 45, 4};
        static constexpr double kHu[8] = {-1000, 40, 1100, 8, 40, 28, 10, -900};
        const double f = ct ? 1.0 : 1.0 + field * (0.5 * x / 96 + 0.5 * z / 96);
        p.image.at(i, j, k) = static_cast<float>((ct ? kHu[l] : kT1[l]) * f);
      }
  // Partial volume (a scanner's point spread), then the noise (magnitude noise in a T1).
  p.image = segment::smooth_gaussian(p.image, 1.0);
  for (float& v : p.image.data) {
    const double n = v + noise(rng);
    v = static_cast<float>(ct ? n : std::abs(n));
  }
  return p;
}

}  // namespace hewmesh::test
