#include <hewmesh/error.h>
#include <hewmesh/segment/head_enclosure.h>

#include <tbb/parallel_for.h>

#include <string>

namespace hewmesh::segment {

namespace {

// One direction (dx, dy, dz): hit[v] = the ray from v meets the wall first. Voxels are visited so that
// v + d comes before v (z, then y, then x in the direction's order); a plane's rows run in parallel
// unless the direction stays in the plane and crosses rows.
void sweep(const Grid& g, std::span<const uint8_t> wall, std::span<const uint8_t> escape, int dx, int dy, int dz,
           std::vector<uint8_t>& hit, std::vector<uint8_t>& count) {
  const auto& d = g.dims;
  const auto step_order = [](int delta, int64_t n, int64_t k) { return delta > 0 ? n - 1 - k : k; };
  for (int64_t kz = 0; kz < d[2]; ++kz) {
    const int64_t z = step_order(dz, d[2], kz);
    const auto row = [&](int64_t y) {
      for (int64_t kx = 0; kx < d[0]; ++kx) {
        const int64_t x = step_order(dx, d[0], kx);
        const auto i = static_cast<std::size_t>(g.index(x, y, z));
        uint8_t h = 0;
        if (wall[i]) h = 1;
        else if (!escape[i] && g.contains(x + dx, y + dy, z + dz)) {
          const auto j = static_cast<std::size_t>(g.index(x + dx, y + dy, z + dz));
          h = wall[j] ? 1 : escape[j] ? 0 : hit[j];
        }
        hit[i] = h;
        count[i] = static_cast<uint8_t>(count[i] + h);
      }
    };
    if (dz != 0 || dy == 0) {  // rows depend on the previous plane or on themselves only
      tbb::parallel_for(int64_t{0}, d[1], row);
    } else {
      for (int64_t ky = 0; ky < d[1]; ++ky) row(step_order(dy, d[1], ky));
    }
  }
}

}  // namespace

std::vector<uint8_t> enclosure_counts(const Grid& g, std::span<const uint8_t> wall, std::span<const uint8_t> escape) {
  for (std::size_t s : {wall.size(), escape.size()})
    if (static_cast<int64_t>(s) != g.voxel_count())
      fail(ErrorKind::InvalidInput, "enclosure_counts: a mask has " + std::to_string(s) + " voxels, the grid " +
                                        std::to_string(g.voxel_count()));
  std::vector<uint8_t> count(wall.size(), 0), hit(wall.size(), 0);
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (dx || dy || dz) sweep(g, wall, escape, dx, dy, dz, hit, count);
  return count;
}

}  // namespace hewmesh::segment
