#include <hewmesh/error.h>
#include <hewmesh/core/hex_topology.h>
#include <hewmesh/mesh/pillow_hex.h>
#include <hewmesh/core/hex_quality.h>
#include <hewmesh/core/stopwatch.h>

#include "../core/parallel.h"

#include <tbb/parallel_sort.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <limits>

namespace hewmesh::mesh {
namespace {

uint64_t copy_key(int32_t v, uint16_t material) { return (static_cast<uint64_t>(v) << 16) | material; }

struct Copies {
  std::vector<uint64_t> keys;  // sorted (vertex, material) pairs that get an inner copy
  std::vector<int32_t> first;  // keys of vertex v: [first[v], first[v + 1])
  int32_t base = 0;            // copy i has vertex index base + i
  void index(std::size_t vertices) {
    first.assign(vertices + 1, 0);
    for (uint64_t k : keys) first[static_cast<std::size_t>(k >> 16) + 1]++;
    for (std::size_t v = 0; v < vertices; ++v) first[v + 1] += first[v];
  }
  int32_t find(int32_t v, uint16_t m) const {
    for (int32_t i = first[static_cast<std::size_t>(v)]; i < first[static_cast<std::size_t>(v) + 1]; ++i)
      if (keys[static_cast<std::size_t>(i)] == copy_key(v, m)) return base + i;
    return -1;
  }
};

struct Placement {
  std::vector<Eigen::Vector3d> normal, centroid;  // per copy: summed inward unit normals, centroid offsets
  std::vector<double> length;                     // summed boundary edge lengths
  std::vector<int> edges;
};

// Worst corner scaled Jacobian over the hexes incident to one vertex.
double local_quality(const HexMesh& m, const std::vector<int64_t>& start, const std::vector<int32_t>& inc, std::size_t c) {
  double q = 1.0;
  for (int64_t i = start[c]; i < start[c + 1]; ++i)
    q = std::min(q, core::hex_scaled_jacobian(core::hex_points(m, static_cast<std::size_t>(inc[static_cast<std::size_t>(i)]))));
  return q;
}

}  // namespace

void pillow_hex(HexMesh& m, const PillowHexParams& params, PillowHexReport* report) {
  const core::Stopwatch t0;
  if (!(params.thickness > 0 && params.thickness < 1))
    fail(ErrorKind::InvalidInput, "pillowing: thickness must be in (0, 1)");
  PillowHexReport rep;
  const std::vector<int64_t> nb = core::hex_face_neighbours(m);
  rep.doublets_before = core::count_doublets(m, nb);
  std::vector<int64_t> faces;
  for (std::size_t f = 0; f < nb.size(); ++f)
    if (core::is_material_boundary(m, nb, static_cast<int64_t>(f))) faces.push_back(static_cast<int64_t>(f));
  if (faces.empty()) {
    if (report) *report = rep;
    return;
  }
  // Step 1: one copy per (boundary vertex, material).
  Copies cp;
  cp.base = static_cast<int32_t>(m.vertices.size());
  std::vector<uint8_t> on_boundary(m.vertices.size(), 0);
  std::vector<std::array<int32_t, 4>> quads(faces.size());
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const auto h = static_cast<std::size_t>(faces[i] / 6);
    quads[i] = core::hex_face(m, h, static_cast<int>(faces[i] % 6));
    for (int32_t v : quads[i]) {
      cp.keys.push_back(copy_key(v, m.materials[h]));
      on_boundary[static_cast<std::size_t>(v)] = 1;
    }
  }
  tbb::parallel_sort(cp.keys.begin(), cp.keys.end());
  cp.keys.erase(std::unique(cp.keys.begin(), cp.keys.end()), cp.keys.end());
  cp.index(m.vertices.size());
  HEWMESH_ASSERT(m.vertices.size() + cp.keys.size() < static_cast<std::size_t>(INT32_MAX), "too many vertices");
  const std::size_t nc = cp.keys.size();
  rep.new_vertices = static_cast<int64_t>(nc);

  // Step 2: where the copies go (inward normals of the boundary quads; centroids of the hexes).
  Placement pl{std::vector<Eigen::Vector3d>(nc, Eigen::Vector3d::Zero()), std::vector<Eigen::Vector3d>(nc, Eigen::Vector3d::Zero()),
               std::vector<double>(nc, 0.0), std::vector<int>(nc, 0)};
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const uint16_t mat = m.materials[static_cast<std::size_t>(faces[i] / 6)];
    const auto& q = quads[i];
    auto X = [&](int k) -> const Eigen::Vector3d& { return m.vertices[static_cast<std::size_t>(q[static_cast<std::size_t>(k)])]; };
    const Eigen::Vector3d n = (X(2) - X(0)).cross(X(3) - X(1));
    const double nn = n.norm();
    for (int k = 0; k < 4; ++k) {
      const auto c = static_cast<std::size_t>(cp.find(q[static_cast<std::size_t>(k)], mat) - cp.base);
      if (nn > 0) pl.normal[c] -= n / nn;
      pl.length[c] += (X((k + 1) % 4) - X(k)).norm() + (X((k + 3) % 4) - X(k)).norm();
      pl.edges[c] += 2;
    }
  }
  // Step 3: the material's hexes switch to the copies.
  for (std::size_t h = 0; h < m.hexes.size(); ++h) {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (int32_t v : m.hexes[h]) centre += m.vertices[static_cast<std::size_t>(v)];
    centre /= 8.0;
    for (int32_t& v : m.hexes[h]) {
      if (!on_boundary[static_cast<std::size_t>(v)]) continue;
      const int32_t c = cp.find(v, m.materials[h]);
      if (c < 0) continue;
      pl.centroid[static_cast<std::size_t>(c - cp.base)] += centre - m.vertices[static_cast<std::size_t>(v)];
      v = c;
    }
  }
  m.vertices.resize(m.vertices.size() + nc);
  const std::size_t first_hexes = m.hexes.size();  // the input's hexes (the pillow hexes come after)
  // Each copy goes inwards along the sum of the unit mean normals of the distinct directions its
  // boundary quads face (quads within 45 degrees of each other count as one direction), so that each
  // face of a staircase corner pulls equally: a plain mean of the quad normals at a vertex with three
  // coplanar quads and two side quads leans the copy so far from the side quads that their pillow hexes
  // shear to a scaled Jacobian near 0.3. Where the directions cancel (a boundary folded back on
  // itself) the copy goes towards the centroids of its hexes instead.
  std::vector<Eigen::Vector3d> offset(nc, Eigen::Vector3d::Zero());
  {
    std::vector<int64_t> fstart(nc + 1, 0);
    for (std::size_t i = 0; i < faces.size(); ++i) {
      const uint16_t mat = m.materials[static_cast<std::size_t>(faces[i] / 6)];
      for (int32_t v : quads[i]) fstart[static_cast<std::size_t>(cp.find(v, mat) - cp.base) + 1]++;
    }
    for (std::size_t c = 0; c < nc; ++c) fstart[c + 1] += fstart[c];
    std::vector<Eigen::Vector3d> fn(static_cast<std::size_t>(fstart[nc]));
    std::vector<int64_t> fill(fstart.begin(), fstart.end() - 1);
    for (std::size_t i = 0; i < faces.size(); ++i) {
      const uint16_t mat = m.materials[static_cast<std::size_t>(faces[i] / 6)];
      const auto& q = quads[i];
      auto X = [&](int k) -> const Eigen::Vector3d& { return m.vertices[static_cast<std::size_t>(q[static_cast<std::size_t>(k)])]; };
      const Eigen::Vector3d n = (X(3) - X(1)).cross(X(2) - X(0));  // inward
      const Eigen::Vector3d u = n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::Zero();
      for (int32_t v : q) fn[static_cast<std::size_t>(fill[static_cast<std::size_t>(cp.find(v, mat) - cp.base)]++)] = u;
    }
    core::detail::for_each_index(nc, [&](std::size_t c) {
      std::array<Eigen::Vector3d, 12> cluster;
      int nclusters = 0;
      for (int64_t i = fstart[c]; i < fstart[c + 1]; ++i) {
        const Eigen::Vector3d& u = fn[static_cast<std::size_t>(i)];
        int k = 0;
        while (k < nclusters && cluster[static_cast<std::size_t>(k)].normalized().dot(u) < 0.7071) ++k;
        if (k == nclusters) {
          if (nclusters == 12) continue;
          cluster[static_cast<std::size_t>(nclusters++)] = Eigen::Vector3d::Zero();
        }
        cluster[static_cast<std::size_t>(k)] += u;
      }
      for (int k = 0; k < nclusters; ++k)
        if (cluster[static_cast<std::size_t>(k)].norm() > 0) offset[c] += cluster[static_cast<std::size_t>(k)].normalized();
    });
  }
  auto direction = [&](std::size_t c, bool use_centroid) {
    if (!use_centroid && offset[c].norm() > 0.5) return Eigen::Vector3d(offset[c].normalized());
    return pl.centroid[c].norm() > 0 ? Eigen::Vector3d(pl.centroid[c].normalized()) : Eigen::Vector3d(pl.normal[c].normalized());
  };
  // How far a copy may go: thickness × the mean edge of its boundary quads, but no more than thickness ×
  // the edge of each of its material's hexes at the vertex that is most aligned with the direction. On
  // cubes both are the edge; on anisotropic cells (a 1 × 1 × 3 mm image) the mean mixes the short and
  // long edges, and the copies of the two faces of a one-cell plate one short edge wide would meet in
  // its middle (coincident vertices, flat pillow hexes).
  std::array<std::vector<double>, 2> reach{std::vector<double>(nc, std::numeric_limits<double>::infinity()),
                                           std::vector<double>(nc, std::numeric_limits<double>::infinity())};
  for (std::size_t h = 0; h < first_hexes; ++h) {
    const auto& hex = m.hexes[h];
    auto position = [&](int32_t w) -> const Eigen::Vector3d& {
      return m.vertices[static_cast<std::size_t>(w >= cp.base ? static_cast<int32_t>(cp.keys[static_cast<std::size_t>(w - cp.base)] >> 16) : w)];
    };
    for (int k = 0; k < 8; ++k) {
      if (hex[static_cast<std::size_t>(k)] < cp.base) continue;
      const auto c = static_cast<std::size_t>(hex[static_cast<std::size_t>(k)] - cp.base);
      const int lo = k < 4 ? 0 : 4, j = k - lo;
      const std::array<int, 3> nbr{lo + (j + 1) % 4, lo + (j + 3) % 4, k < 4 ? k + 4 : k - 4};
      const Eigen::Vector3d& x = position(hex[static_cast<std::size_t>(k)]);
      for (int cen = 0; cen < 2; ++cen) {
        const Eigen::Vector3d d = direction(c, cen == 1);
        double best = -1, length = 0;
        for (int n : nbr) {
          const Eigen::Vector3d e = position(hex[static_cast<std::size_t>(n)]) - x;
          const double len = e.norm();
          const double a = len > 0 ? std::abs(e.dot(d)) / len : 0;
          if (a > best) best = a, length = len;
        }
        if (length > 0) reach[static_cast<std::size_t>(cen)][c] = std::min(reach[static_cast<std::size_t>(cen)][c], length);
      }
    }
  }
  auto place = [&](std::size_t c, double scale, bool use_centroid) {
    const auto v = static_cast<std::size_t>(cp.keys[c] >> 16);
    const double along = std::min(pl.length[c] / pl.edges[c], reach[use_centroid ? 1 : 0][c]);
    m.vertices[static_cast<std::size_t>(cp.base) + c] = m.vertices[v] + scale * params.thickness * along * direction(c, use_centroid);
  };
  core::detail::for_each_index(nc, [&](std::size_t c) { place(c, 1.0, false); });
  // Step 4: the pillow hexes.
  const std::size_t first_pillow = m.hexes.size();
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const uint16_t mat = m.materials[static_cast<std::size_t>(faces[i] / 6)];
    const auto& q = quads[i];
    std::array<int32_t, 8> h{};
    for (int k = 0; k < 4; ++k) {
      h[static_cast<std::size_t>(k)] = cp.find(q[static_cast<std::size_t>(k)], mat);
      h[static_cast<std::size_t>(k + 4)] = q[static_cast<std::size_t>(k)];
    }
    m.hexes.push_back(h);
    m.materials.push_back(mat);
  }
  rep.pillowed_faces = static_cast<int64_t>(m.hexes.size() - first_pillow);
  // Step 5: copies whose hexes are not positive try closer and centroid-ward positions.
  std::vector<int64_t> start(nc + 1, 0);
  for (const auto& h : m.hexes)
    for (int32_t v : h)
      if (v >= cp.base) start[static_cast<std::size_t>(v - cp.base) + 1]++;
  for (std::size_t c = 0; c < nc; ++c) start[c + 1] += start[c];
  std::vector<int32_t> inc(static_cast<std::size_t>(start[nc]));
  {
    std::vector<int64_t> fill(start.begin(), start.end() - 1);
    for (std::size_t h = 0; h < m.hexes.size(); ++h)
      for (int32_t v : m.hexes[h])
        if (v >= cp.base) inc[static_cast<std::size_t>(fill[static_cast<std::size_t>(v - cp.base)]++)] = static_cast<int32_t>(h);
  }
  const std::vector<std::size_t> bad =
      core::detail::indices_where(nc, [&](std::size_t c) { return local_quality(m, start, inc, c) <= 0; });
  for (int pass = 0; pass < 3; ++pass)
    for (std::size_t c : bad) {
      double best = local_quality(m, start, inc, c);
      if (best > 0) continue;
      const Eigen::Vector3d keep = m.vertices[static_cast<std::size_t>(cp.base) + c];
      Eigen::Vector3d best_x = keep;
      for (bool cen : {false, true})
        for (double s : {1.0, 0.6, 0.35, 0.2}) {
          place(c, s, cen);
          const double q = local_quality(m, start, inc, c);
          if (q > best) best = q, best_x = m.vertices[static_cast<std::size_t>(cp.base) + c];
        }
      m.vertices[static_cast<std::size_t>(cp.base) + c] = best_x;
      rep.adjusted_vertices += best_x != keep;
    }
  std::vector<uint8_t> counted(m.hexes.size(), 0);
  for (std::size_t c : bad)
    for (int64_t i = start[c]; i < start[c + 1]; ++i) {
      const auto h = static_cast<std::size_t>(inc[static_cast<std::size_t>(i)]);
      if (!counted[h] && core::hex_min_jacobian(core::hex_points(m, h)) <= 0) rep.non_positive_hexes++;
      counted[h] = 1;
    }
  rep.doublets_after = core::count_doublets(m);
  rep.seconds = t0.seconds();
  if (report) *report = rep;
}

}  // namespace hewmesh::mesh
