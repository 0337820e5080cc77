// Head-like label volumes made by code for the head meshing tests.
#pragma once
#include <hewmesh/segment/head_tissues.h>
#include <hewmesh/segment/head_topology.h>
#include <hewmesh/volume.h>

#include <cmath>
#include <cstdint>
#include <random>

namespace hewmesh::test {

// Nested spheres WM, GM, CSF, skull, scalp on a 30³ grid of 1 mm voxels, the CSF and the skull one
// voxel thick, then a fraction of the voxels (drawn by seed) copying a random face neighbour's label,
// and the head rules enforced (as the pipeline does on its meshing grid): ragged thin layers, full of
// the non-manifold spots that the hex repair relabels.
inline LabelVolume ragged_head(uint32_t seed) {
  using namespace segment;
  const int64_t n = 30;
  LabelVolume l(Grid::axis_aligned({n, n, n}, {1, 1, 1}), kHeadBackground);
  for (int64_t z = 0; z < n; ++z)
    for (int64_t y = 0; y < n; ++y)
      for (int64_t x = 0; x < n; ++x) {
        const double r = std::sqrt((x - 14.6) * (x - 14.6) + (y - 15.2) * (y - 15.2) + (z - 14.9) * (z - 14.9));
        uint16_t v = kHeadBackground;
        if (r < 13.5) v = kHeadScalp;
        if (r < 11.5) v = kHeadSkull;
        if (r < 10.5) v = kHeadCsf;
        if (r < 9.5) v = kHeadGm;
        if (r < 6) v = kHeadWm;
        l.at(x, y, z) = v;
      }
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const double fraction = 0.1 + 0.3 * u(rng);
  const LabelVolume in = l;
  for (int64_t z = 1; z + 1 < n; ++z)
    for (int64_t y = 1; y + 1 < n; ++y)
      for (int64_t x = 1; x + 1 < n; ++x) {
        if (u(rng) > fraction) continue;
        const int a = static_cast<int>(u(rng) * 6);
        int64_t d[3] = {0, 0, 0};
        d[a / 2] = a % 2 ? 1 : -1;
        l.at(x, y, z) = in.at(x + d[0], y + d[1], z + d[2]);
      }
  enforce_head_topology(l);
  return l;
}


}  // namespace hewmesh::test
