#include <hewmesh/error.h>
#include <hewmesh/segment/merge_segments.h>

#include <algorithm>
#include <array>
#include <vector>

namespace hewmesh::segment {

namespace {

// f(j) for every 6-neighbour j of voxel i inside the grid.
struct FaceNeighbours {
  int64_t nx, ny, nz, step[3];
  explicit FaceNeighbours(const Grid& g)
      : nx(g.dims[0]), ny(g.dims[1]), nz(g.dims[2]), step{1, g.dims[0], g.dims[0] * g.dims[1]} {}
  template <class F>
  void operator()(int64_t i, F&& f) const {
    const int64_t x = i % nx, y = (i / nx) % ny, z = i / (nx * ny);
    const int64_t c[3] = {x, y, z}, d[3] = {nx, ny, nz};
    for (int a = 0; a < 3; ++a) {
      if (c[a] > 0) f(i - step[a]);
      if (c[a] + 1 < d[a]) f(i + step[a]);
    }
  }
};

// The 6-connected components of equal labels among clustered voxels, numbered in scan order of their
// first voxel: comp[i] (−1 outside), and each component's size and label.
struct Components {
  std::vector<int32_t> comp;
  std::vector<int64_t> size;
  std::vector<uint8_t> label;
};

// Two-pass labelling with union-find, so that no per-voxel search stack is needed: the first pass gives
// each voxel the provisional id of an earlier face neighbour (−x, −y, −z) with its label, or a new one, and
// unites the ids of the others; the second numbers the roots. A component's smallest provisional id is its
// first voxel's (the first voxel has no earlier neighbour in the component, and ids are handed out in scan
// order), and every union keeps the smaller root, so numbering the roots in increasing order numbers the
// components in scan order of their first voxel, as a depth-first search from each unvisited voxel does.
// Memory: comp (int32 per voxel) and two int32 per provisional id.
Components label_components(const FaceNeighbours& nb, int64_t n, std::span<const uint8_t> labels,
                            ClusterFlags inside) {
  Components cs;
  cs.comp.assign(static_cast<std::size_t>(n), -1);
  std::vector<int32_t> parent;
  auto find = [&](int32_t a) {
    int32_t r = a;
    while (parent[static_cast<std::size_t>(r)] != r) r = parent[static_cast<std::size_t>(r)];
    while (parent[static_cast<std::size_t>(a)] != r) {  // path compression
      const int32_t next = parent[static_cast<std::size_t>(a)];
      parent[static_cast<std::size_t>(a)] = r;
      a = next;
    }
    return r;
  };
  const int64_t step[3] = {1, nb.nx, nb.nx * nb.ny};
  int64_t x = 0, y = 0, z = 0;
  for (int64_t i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    if (inside[u]) {
      const uint8_t l = labels[u];
      const bool has[3] = {x > 0, y > 0, z > 0};
      int32_t id = -1;
      for (int a = 0; a < 3; ++a) {
        if (!has[a]) continue;
        const auto v = static_cast<std::size_t>(i - step[a]);
        if (!inside[v] || labels[v] != l) continue;
        const int32_t r = find(cs.comp[v]);
        if (id < 0) {
          id = r;
        } else if (r != id) {
          const int32_t lo = std::min(r, id), hi = std::max(r, id);
          parent[static_cast<std::size_t>(hi)] = lo;
          id = lo;
        }
      }
      if (id < 0) {
        id = static_cast<int32_t>(parent.size());
        parent.push_back(id);
      }
      cs.comp[u] = id;
    }
    if (++x == nb.nx) {
      x = 0;
      if (++y == nb.ny) {
        y = 0;
        ++z;
      }
    }
  }
  // Roots in increasing order get the final ids; every other id takes its root's (a root is smaller).
  std::vector<int32_t> final_id(parent.size());
  for (std::size_t p = 0; p < parent.size(); ++p) {
    const int32_t r = find(static_cast<int32_t>(p));
    if (r == static_cast<int32_t>(p)) {
      final_id[p] = static_cast<int32_t>(cs.size.size());
      cs.size.push_back(0);
      cs.label.push_back(0);
    } else {
      final_id[p] = final_id[static_cast<std::size_t>(r)];
    }
  }
  std::vector<int32_t>().swap(parent);
  for (int64_t i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    if (!inside[u]) continue;
    const int32_t c = final_id[static_cast<std::size_t>(cs.comp[u])];
    cs.comp[u] = c;
    ++cs.size[static_cast<std::size_t>(c)];
    cs.label[static_cast<std::size_t>(c)] = labels[u];
  }
  return cs;
}

// small[c]: the index of component c among the components to merge (smaller than min_voxels and not the
// largest of its label, so that no class disappears), −1 for the others; *count: how many.
std::vector<int32_t> small_components(const Components& cs, int classes, int64_t min_voxels, int32_t* count) {
  std::vector<int32_t> largest(static_cast<std::size_t>(classes), -1);
  for (std::size_t c = 0; c < cs.size.size(); ++c) {
    int32_t& b = largest[cs.label[c]];
    if (b < 0 || cs.size[c] > cs.size[static_cast<std::size_t>(b)]) b = static_cast<int32_t>(c);
  }
  std::vector<int32_t> small(cs.size.size(), -1);
  *count = 0;
  for (std::size_t c = 0; c < cs.size.size(); ++c)
    if (cs.size[c] < min_voxels && largest[cs.label[c]] != static_cast<int32_t>(c)) small[c] = (*count)++;
  return small;
}

// For each small component, the label it shares the most faces with (ties: the lower label; −1: none).
std::vector<int> merge_targets(const FaceNeighbours& nb, int64_t n, std::span<const uint8_t> labels,
                               ClusterFlags inside, const Components& cs,
                               const std::vector<int32_t>& small, int32_t nsmall, int classes) {
  const auto L = static_cast<std::size_t>(classes);
  std::vector<int32_t> faces(static_cast<std::size_t>(nsmall) * L, 0);
  for (int64_t i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    if (!inside[u]) continue;
    const int32_t si = small[static_cast<std::size_t>(cs.comp[u])];
    if (si < 0) continue;
    nb(i, [&](int64_t j) {
      const auto v = static_cast<std::size_t>(j);
      if (inside[v] && labels[v] != labels[u]) ++faces[static_cast<std::size_t>(si) * L + labels[v]];
    });
  }
  std::vector<int> target(static_cast<std::size_t>(nsmall), -1);
  for (int32_t si = 0; si < nsmall; ++si) {
    int32_t best_faces = 0;
    for (std::size_t k = 0; k < L; ++k) {
      const int32_t fk = faces[static_cast<std::size_t>(si) * L + k];
      if (fk > best_faces) {
        best_faces = fk;
        target[static_cast<std::size_t>(si)] = static_cast<int>(k);
      }
    }
  }
  return target;
}

// One pass: label components, merge the small ones. Returns {segments merged, voxels merged, components}.
std::array<int64_t, 3> merge_pass(const Grid& grid, std::span<uint8_t> labels, ClusterFlags inside,
                                  int classes, int64_t min_voxels) {
  const int64_t n = grid.voxel_count();
  const FaceNeighbours nb(grid);
  const Components cs = label_components(nb, n, labels, inside);
  int32_t nsmall = 0;
  const std::vector<int32_t> small = small_components(cs, classes, min_voxels, &nsmall);
  const auto components = static_cast<int64_t>(cs.size.size());
  if (nsmall == 0) return {0, 0, components};
  const std::vector<int> target = merge_targets(nb, n, labels, inside, cs, small, nsmall, classes);
  int64_t merged = 0, voxels = 0;
  for (std::size_t c = 0; c < cs.size.size(); ++c)
    if (small[c] >= 0 && target[static_cast<std::size_t>(small[c])] >= 0) {
      ++merged;
      voxels += cs.size[c];
    }
  for (int64_t i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    if (!inside[u]) continue;
    const int32_t si = small[static_cast<std::size_t>(cs.comp[u])];
    if (si >= 0 && target[static_cast<std::size_t>(si)] >= 0) labels[u] = static_cast<uint8_t>(target[static_cast<std::size_t>(si)]);
  }
  return {merged, voxels, components};
}

}  // namespace

MergeSegmentsReport merge_small_segments(const Grid& grid, std::span<uint8_t> labels, ClusterFlags inside,
                                         int classes, int64_t min_voxels, int max_passes) {
  HEWMESH_ASSERT(static_cast<int64_t>(labels.size()) == grid.voxel_count() && inside.covers(labels.size()),
                 "labels/inside do not match the grid");
  HEWMESH_ASSERT(grid.voxel_count() < (int64_t(1) << 31), "merge_small_segments: volume too large for int32 ids");
  MergeSegmentsReport r;
  if (min_voxels <= 1) return r;
  for (int pass = 0; pass < max_passes; ++pass) {
    auto [merged, voxels, comps] = merge_pass(grid, labels, inside, classes, min_voxels);
    if (pass == 0) r.components = comps;
    r.passes = pass + 1;
    r.merged_segments += merged;
    r.merged_voxels += voxels;
    if (merged == 0) break;
  }
  return r;
}

}  // namespace hewmesh::segment
