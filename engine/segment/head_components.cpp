#include <hewmesh/error.h>
#include <hewmesh/segment/head_components.h>

#include <tbb/parallel_for.h>

#include <array>
#include <string>

namespace hewmesh::segment {

namespace {

void check_size(const Grid& g, std::size_t size, const char* what) {
  if (static_cast<int64_t>(size) != g.voxel_count())
    fail(ErrorKind::InvalidInput, std::string(what) + ": " + std::to_string(size) + " voxels, the grid has " +
                                      std::to_string(g.voxel_count()));
}

// f(j) for each neighbour j of voxel i inside the grid, by face or by full connectivity.
struct Neighbours {
  int64_t n[3];
  bool full;
  Neighbours(const Grid& g, Connectivity c) : n{g.dims[0], g.dims[1], g.dims[2]}, full(c == Connectivity::Full) {}
  template <class F>
  void operator()(int64_t i, F&& f) const {
    const int64_t x = i % n[0], y = (i / n[0]) % n[1], z = i / (n[0] * n[1]);
    if (!full) {
      if (x > 0) f(i - 1);
      if (x + 1 < n[0]) f(i + 1);
      if (y > 0) f(i - n[0]);
      if (y + 1 < n[1]) f(i + n[0]);
      if (z > 0) f(i - n[0] * n[1]);
      if (z + 1 < n[2]) f(i + n[0] * n[1]);
      return;
    }
    for (int64_t dz = -1; dz <= 1; ++dz) {
      if (z + dz < 0 || z + dz >= n[2]) continue;
      for (int64_t dy = -1; dy <= 1; ++dy) {
        if (y + dy < 0 || y + dy >= n[1]) continue;
        for (int64_t dx = -1; dx <= 1; ++dx) {
          if ((dx | dy | dz) == 0 || x + dx < 0 || x + dx >= n[0]) continue;
          f(i + dx + n[0] * (dy + n[1] * dz));
        }
      }
    }
  }
};

// Marks (in `reached`) every voxel of `mask` connected to one already marked, from the stack.
void flood(const Neighbours& nb, std::span<const uint8_t> mask, Mask& reached, std::vector<int64_t>& stack) {
  while (!stack.empty()) {
    const int64_t i = stack.back();
    stack.pop_back();
    nb(i, [&](int64_t j) {
      const auto u = static_cast<std::size_t>(j);
      if (mask[u] && !reached[u]) {
        reached[u] = 1;
        stack.push_back(j);
      }
    });
  }
}

// One 2D slice (normal to `axis`, at index k): background regions that do not reach its border are set
// in `out`.
void fill_slice(const Grid& g, std::span<const uint8_t> mask, int axis, int64_t k, Mask& out) {
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  const int64_t na = g.dims[static_cast<std::size_t>(a)], nb = g.dims[static_cast<std::size_t>(b)];
  const std::array<int64_t, 3> step{1, g.dims[0], g.dims[0] * g.dims[1]};
  const int64_t base = k * step[static_cast<std::size_t>(axis)];
  const auto at = [&](int64_t u, int64_t v) {
    return static_cast<std::size_t>(base + u * step[static_cast<std::size_t>(a)] + v * step[static_cast<std::size_t>(b)]);
  };
  std::vector<uint8_t> outside(static_cast<std::size_t>(na * nb), 0);
  std::vector<int64_t> stack;
  const auto seed = [&](int64_t u, int64_t v) {
    const auto s = static_cast<std::size_t>(u + na * v);
    if (!mask[at(u, v)] && !outside[s]) {
      outside[s] = 1;
      stack.push_back(u + na * v);
    }
  };
  for (int64_t u = 0; u < na; ++u) seed(u, 0), seed(u, nb - 1);
  for (int64_t v = 0; v < nb; ++v) seed(0, v), seed(na - 1, v);
  while (!stack.empty()) {
    const int64_t s = stack.back();
    stack.pop_back();
    const int64_t u = s % na, v = s / na;
    if (u > 0) seed(u - 1, v);
    if (u + 1 < na) seed(u + 1, v);
    if (v > 0) seed(u, v - 1);
    if (v + 1 < nb) seed(u, v + 1);
  }
  for (int64_t v = 0; v < nb; ++v)
    for (int64_t u = 0; u < na; ++u)
      if (!mask[at(u, v)] && !outside[static_cast<std::size_t>(u + na * v)]) out[at(u, v)] = 1;
}

}  // namespace

int32_t Components::largest() const {
  int32_t best = -1;
  for (std::size_t c = 0; c < size.size(); ++c)
    if (best < 0 || size[c] > size[static_cast<std::size_t>(best)]) best = static_cast<int32_t>(c);
  return best;
}

Components label_components(const Grid& grid, std::span<const uint8_t> mask, Connectivity c) {
  check_size(grid, mask.size(), "label_components: mask");
  const Neighbours nb(grid, c);
  Components cs;
  cs.id.assign(mask.size(), -1);
  std::vector<int64_t> stack;
  for (int64_t s = 0; s < static_cast<int64_t>(mask.size()); ++s) {
    if (!mask[static_cast<std::size_t>(s)] || cs.id[static_cast<std::size_t>(s)] >= 0) continue;
    const auto id = static_cast<int32_t>(cs.size.size());
    int64_t count = 0;
    cs.id[static_cast<std::size_t>(s)] = id;
    stack.push_back(s);
    while (!stack.empty()) {
      const int64_t i = stack.back();
      stack.pop_back();
      ++count;
      nb(i, [&](int64_t j) {
        const auto u = static_cast<std::size_t>(j);
        if (mask[u] && cs.id[u] < 0) {
          cs.id[u] = id;
          stack.push_back(j);
        }
      });
    }
    cs.size.push_back(count);
  }
  return cs;
}

Mask largest_component(const Grid& grid, std::span<const uint8_t> mask, Connectivity c) {
  const Components cs = label_components(grid, mask, c);
  const int32_t best = cs.largest();
  Mask out(mask.size(), 0);
  if (best < 0) return out;
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = cs.id[i] == best;
  return out;
}

Mask components_touching(const Grid& grid, std::span<const uint8_t> mask, std::span<const uint8_t> seeds, Connectivity c) {
  check_size(grid, mask.size(), "components_touching: mask");
  check_size(grid, seeds.size(), "components_touching: seeds");
  Mask reached(mask.size(), 0);
  std::vector<int64_t> stack;
  for (std::size_t i = 0; i < mask.size(); ++i)
    if (mask[i] && seeds[i]) {
      reached[i] = 1;
      stack.push_back(static_cast<int64_t>(i));
    }
  flood(Neighbours(grid, c), mask, reached, stack);
  return reached;
}

Mask fill_holes(const Grid& grid, std::span<const uint8_t> mask) {
  check_size(grid, mask.size(), "fill_holes: mask");
  Mask background(mask.size());
  for (std::size_t i = 0; i < mask.size(); ++i) background[i] = !mask[i];
  Mask border(mask.size(), 0);
  const auto& d = grid.dims;
  for (int64_t z = 0; z < d[2]; ++z)
    for (int64_t y = 0; y < d[1]; ++y)
      for (int64_t x = 0; x < d[0]; ++x)
        if (x == 0 || y == 0 || z == 0 || x + 1 == d[0] || y + 1 == d[1] || z + 1 == d[2])
          border[static_cast<std::size_t>(grid.index(x, y, z))] = 1;
  const Mask outside = components_touching(grid, background, border, Connectivity::Face);
  Mask out(mask.size());
  for (std::size_t i = 0; i < mask.size(); ++i) out[i] = mask[i] || !outside[i];
  return out;
}

Mask fill_holes_in_slices(const Grid& grid, std::span<const uint8_t> mask, unsigned axes) {
  check_size(grid, mask.size(), "fill_holes_in_slices: mask");
  Mask out(mask.begin(), mask.end());
  for (int axis = 0; axis < 3; ++axis) {
    if (!(axes & (1u << axis))) continue;
    // Slices write disjoint voxels; a voxel filled in one axis's pass is only ever set to 1 again.
    tbb::parallel_for(int64_t{0}, grid.dims[static_cast<std::size_t>(axis)],
                      [&](int64_t k) { fill_slice(grid, mask, axis, k, out); });
  }
  return out;
}

}  // namespace hewmesh::segment
