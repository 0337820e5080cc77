#include <hewmesh/picture/quality_colour.h>

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace hewmesh::picture {

std::array<float, 3> quality_colour(double t) {
  static const std::array<std::array<float, 3>, 5> stops{
      {{0.84f, 0.15f, 0.16f}, {0.99f, 0.60f, 0.20f}, {0.98f, 0.90f, 0.35f}, {0.45f, 0.78f, 0.40f}, {0.23f, 0.47f, 0.85f}}};
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * (stops.size() - 1);
  auto i = std::min<std::size_t>(static_cast<std::size_t>(t), stops.size() - 2);
  float f = static_cast<float>(t - static_cast<double>(i));
  std::array<float, 3> c{};
  for (int k = 0; k < 3; ++k) c[k] = (1 - f) * stops[i][k] + f * stops[i + 1][k];
  return c;
}

}  // namespace hewmesh::picture
