#include "zarr_pyramid.h"

#include <array>
#include <cmath>

#include "../core/parallel.h"

namespace hewmesh::io::detail {

namespace {

Grid half_grid(const Grid& g) {
  Grid h;
  for (int a = 0; a < 3; ++a) h.dims[a] = (g.dims[a] + 1) / 2;
  return h;
}

// f(x, y, z, block, n) for each coarse voxel, with the n <= 8 fine linear indices of its block.
template <class F>
void for_each_block(const Grid& fine, const Grid& coarse, F&& f) {
  core::detail::for_each_index(static_cast<std::size_t>(coarse.dims[2] * coarse.dims[1]), [&](std::size_t zy) {
    const int64_t z = static_cast<int64_t>(zy) / coarse.dims[1], y = static_cast<int64_t>(zy) % coarse.dims[1];
    std::array<int64_t, 8> block;
    for (int64_t x = 0; x < coarse.dims[0]; ++x) {
      int n = 0;
      for (int64_t dz = 0; dz < 2; ++dz)
        for (int64_t dy = 0; dy < 2; ++dy)
          for (int64_t dx = 0; dx < 2; ++dx)
            if (fine.contains(2 * x + dx, 2 * y + dy, 2 * z + dz)) block[n++] = fine.index(2 * x + dx, 2 * y + dy, 2 * z + dz);
      f(coarse.index(x, y, z), block, n);
    }
  }, 1);
}

}  // namespace

Volume downsample_mean(const Volume& v, bool round) {
  Volume out(half_grid(v.grid));
  out.source_type = v.source_type;
  for_each_block(v.grid, out.grid, [&](int64_t c, const std::array<int64_t, 8>& block, int n) {
    double sum = 0;
    for (int i = 0; i < n; ++i) sum += v.data[static_cast<std::size_t>(block[i])];
    const double mean = sum / n;
    out.data[static_cast<std::size_t>(c)] = static_cast<float>(round ? std::nearbyint(mean) : mean);
  });
  return out;
}

LabelVolume downsample_mode(const LabelVolume& l) {
  LabelVolume out(half_grid(l.grid));
  for_each_block(l.grid, out.grid, [&](int64_t c, const std::array<int64_t, 8>& block, int n) {
    uint16_t best = 0;
    int best_count = 0;
    for (int i = 0; i < n; ++i) {
      const uint16_t label = l.data[static_cast<std::size_t>(block[i])];
      int count = 0;
      for (int j = 0; j < n; ++j) count += l.data[static_cast<std::size_t>(block[j])] == label;
      if (count > best_count || (count == best_count && label < best)) best = label, best_count = count;
    }
    out.data[static_cast<std::size_t>(c)] = best;
  });
  return out;
}

}  // namespace hewmesh::io::detail
