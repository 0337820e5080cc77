// Sheet-insertion refinement of a voxel-aligned cube lattice and the pipeline after it (see
// hex_sheet_refinement.h), shared by mesh_hex_adaptive (ratio 3) and mesh_hex_octree (ratio 2).
#include "hex_sheet_refinement.h"

#include "padded_labels.h"

#include <hewmesh/error.h>
#include <hewmesh/core/progress_meter.h>
#include <hewmesh/core/stopwatch.h>

#include <tbb/parallel_sort.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <string>
#include <tuple>

namespace hewmesh::mesh::detail {
namespace {

using Vec = Eigen::Vector3d;
using Hex = std::array<int32_t, 8>;
using Work = SheetWork;

// Corner offsets of a cube in VTK order (hex_mesh.h).
constexpr std::array<std::array<int, 3>, 8> kCorner{
    {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}}};

Vec centroid(const Work& w, std::size_t h) {
  Vec c = Vec::Zero();
  for (int32_t v : w.h[h]) c += w.x[static_cast<std::size_t>(v)];
  return c / 8.0;
}

// One round of pillowing: every group g >= 0 (a slab of the refined set) is a shrink set. Each of its
// boundary quads gets a pillow hex between the quad and inner copies of its vertices, and the group's
// hexes then use the copies. A copy sits at v + Σ t_n n over the distinct inward normals n of the
// group's boundary quads at v (axis-aligned: every boundary lies on lattice planes), with t = interior
// (s / ratio) where the quad faces another group (so that inside the set every cube is cut exactly) and
// t = boundary where it faces a hex outside the set. Conforming in, conforming out.
// With plane.width > 0, group g spans [plane.lo + g · width, plane.lo + (g + 1) · width] across the axis,
// and copies with an internal normal are placed from that plane (see below).
struct GroupPlanes {
  double lo = 0, width = 0;
};

void pillow_round(Work& w, std::vector<int64_t>& origin, const std::vector<int32_t>& group, int axis, double interior,
                  double boundary, GroupPlanes plane = {}) {
  struct Face {
    std::array<int32_t, 4> key;
    int32_t hex;
    int8_t face;
  };
  std::vector<Face> faces;
  for (std::size_t h = 0; h < w.h.size(); ++h) {
    if (group[h] < 0) continue;
    for (int f = 0; f < 6; ++f) {
      Face fc{};
      for (int i = 0; i < 4; ++i) fc.key[static_cast<std::size_t>(i)] = w.h[h][static_cast<std::size_t>(kHexFaces[static_cast<std::size_t>(f)][static_cast<std::size_t>(i)])];
      std::sort(fc.key.begin(), fc.key.end());
      fc.hex = static_cast<int32_t>(h);
      fc.face = static_cast<int8_t>(f);
      faces.push_back(fc);
    }
  }
  // A total order (ties by hex and face), so the parallel sort's result is unique.
  tbb::parallel_sort(faces.begin(), faces.end(),
                     [](const Face& a, const Face& b) { return std::tie(a.key, a.hex, a.face) < std::tie(b.key, b.hex, b.face); });
  struct Boundary {
    int32_t hex;
    int8_t face;
    bool internal;
    int8_t inward;  // internal faces: +1 when the inward normal is +axis
  };
  std::vector<Boundary> bnd;
  for (std::size_t i = 0; i < faces.size();) {
    std::size_t j = i + 1;
    while (j < faces.size() && faces[j].key == faces[i].key) ++j;
    HEWMESH_ASSERT(j - i <= 2, "adaptive hex refinement: a face is shared by three hexes");
    if (j - i == 1) {
      bnd.push_back({faces[i].hex, faces[i].face, false, 0});
    } else {
      const int32_t a = faces[i].hex, b = faces[i + 1].hex;
      if (group[static_cast<std::size_t>(a)] != group[static_cast<std::size_t>(b)]) {
        const bool a_above = group[static_cast<std::size_t>(a)] > group[static_cast<std::size_t>(b)];
        bnd.push_back({a, faces[i].face, true, static_cast<int8_t>(a_above ? 1 : -1)});
        bnd.push_back({b, faces[i + 1].face, true, static_cast<int8_t>(a_above ? -1 : 1)});
      }
    }
    i = j;
  }
  faces.clear();
  faces.shrink_to_fit();
  // Per (vertex, group): the inward normals (axis × 2 + negative) and their thicknesses.
  struct Rec {
    uint64_t key;
    uint8_t normal;
    bool internal;
  };
  std::vector<Rec> recs;
  recs.reserve(bnd.size() * 4);
  auto key_of = [](int32_t v, int32_t g) { return (static_cast<uint64_t>(v) << 20) | static_cast<uint64_t>(g); };
  for (const auto& b : bnd) {
    const auto& hx = w.h[static_cast<std::size_t>(b.hex)];
    const auto& fv = kHexFaces[static_cast<std::size_t>(b.face)];
    uint8_t inward = 0;
    if (b.internal) {
      // Between two slabs: the plane between their cubes, whatever shape earlier rounds gave the quad.
      inward = static_cast<uint8_t>(2 * axis + (b.inward > 0 ? 0 : 1));
    } else {
      // On the refined set's boundary: an original cube face, never moved, so axis-aligned.
      const Vec n = (w.x[static_cast<std::size_t>(hx[static_cast<std::size_t>(fv[2])])] - w.x[static_cast<std::size_t>(hx[static_cast<std::size_t>(fv[0])])])
                        .cross(w.x[static_cast<std::size_t>(hx[static_cast<std::size_t>(fv[3])])] - w.x[static_cast<std::size_t>(hx[static_cast<std::size_t>(fv[1])])]);
      int d = 0;
      for (int a = 1; a < 3; ++a)
        if (std::abs(n[a]) > std::abs(n[d])) d = a;
      HEWMESH_ASSERT(std::abs(n[d]) > 0.99 * n.norm(), "adaptive hex refinement: a refined-set boundary quad is not axis-aligned");
      inward = static_cast<uint8_t>(2 * d + (n[d] > 0 ? 1 : 0));  // outward +: inward −
    }
    const int32_t g = group[static_cast<std::size_t>(b.hex)];
    for (int i = 0; i < 4; ++i) recs.push_back({key_of(hx[static_cast<std::size_t>(fv[static_cast<std::size_t>(i)])], g), inward, b.internal});
  }
  // Equal keys are merged below whatever their order (min and or), so the key alone orders them.
  tbb::parallel_sort(recs.begin(), recs.end(), [](const Rec& a, const Rec& b) { return a.key < b.key; });
  std::vector<uint64_t> keys;
  std::vector<int32_t> copy;
  std::vector<uint8_t> has_copy(w.x.size(), 0);
  for (std::size_t i = 0; i < recs.size();) {
    std::array<double, 6> t{};
    std::array<bool, 6> internal{};
    std::size_t j = i;
    for (; j < recs.size() && recs[j].key == recs[i].key; ++j) {
      internal[recs[j].normal] = internal[recs[j].normal] || recs[j].internal;
      double& tj = t[recs[j].normal];
      const double tk = recs[j].internal ? interior : boundary;
      tj = tj == 0 ? tk : std::min(tj, tk);
    }
    const auto v = static_cast<std::size_t>(recs[i].key >> 20);
    const auto g = static_cast<int64_t>(recs[i].key & 0xFFFFF);
    Vec p = w.x[v];
    for (int c = 0; c < 6; ++c) {
      HEWMESH_ASSERT(!(t[static_cast<std::size_t>(c)] > 0 && t[static_cast<std::size_t>(c ^ 1)] > 0),
                     "adaptive hex refinement: a shrink set's boundary faces both ways at a vertex");
      if (t[static_cast<std::size_t>(c)] == 0) continue;
      if (plane.width > 0 && c / 2 == axis && internal[static_cast<std::size_t>(c)]) {
        // From the plane between the groups, not from v: an earlier round's concave-corner copy may have
        // moved v off that plane, and its copies must still land on the exact sheets either side.
        const double face = plane.lo + plane.width * static_cast<double>(c & 1 ? g + 1 : g);
        p[c / 2] = face + (c & 1 ? -1.0 : 1.0) * t[static_cast<std::size_t>(c)];
      } else {
        p[c / 2] += (c & 1 ? -1.0 : 1.0) * t[static_cast<std::size_t>(c)];
      }
    }
    HEWMESH_ASSERT(w.x.size() < static_cast<std::size_t>(INT32_MAX), "too many vertices for 32-bit indices");
    keys.push_back(recs[i].key);
    copy.push_back(static_cast<int32_t>(w.x.size()));
    w.x.push_back(p);
    has_copy[v] = 1;
    i = j;
  }
  recs.clear();
  recs.shrink_to_fit();
  auto copy_of = [&](int32_t v, int32_t g) {
    const auto it = std::lower_bound(keys.begin(), keys.end(), key_of(v, g));
    return (it != keys.end() && *it == key_of(v, g)) ? copy[static_cast<std::size_t>(it - keys.begin())] : v;
  };
  const std::size_t old = w.h.size();
  for (const auto& b : bnd) {
    const auto& hx = w.h[static_cast<std::size_t>(b.hex)];
    const auto& fv = kHexFaces[static_cast<std::size_t>(b.face)];
    const int32_t g = group[static_cast<std::size_t>(b.hex)];
    Hex p{};
    for (int i = 0; i < 4; ++i) {
      const int32_t v = hx[static_cast<std::size_t>(fv[static_cast<std::size_t>(i)])];
      p[static_cast<std::size_t>(i)] = copy_of(v, g);
      p[static_cast<std::size_t>(i + 4)] = v;
    }
    w.h.push_back(p);
    origin.push_back(origin[static_cast<std::size_t>(b.hex)]);
  }
  for (std::size_t h = 0; h < old; ++h) {
    if (group[h] < 0) continue;
    for (auto& v : w.h[h])
      if (has_copy[static_cast<std::size_t>(v)]) v = copy_of(v, group[h]);
  }
}

}  // namespace

CubeSet dilate26(const CubeSet& s) {
  CubeSet d(s.size, s.lo, s.n);
  for (int64_t k = 0; k < s.n[2]; ++k)
    for (int64_t j = 0; j < s.n[1]; ++j)
      for (int64_t i = 0; i < s.n[0]; ++i) {
        if (!s.in[static_cast<std::size_t>(s.index(i, j, k))]) continue;
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx)
              if (d.valid(i + dx, j + dy, k + dz)) d.set(i + dx, j + dy, k + dz);
      }
  return d;
}

// Adds the other two cubes wherever two cubes of the set meet along an edge with the two others out of
// it, until none does: then every slab of the set one cube thick has a manifold boundary, which is what
// pillowing it as one shrink set needs (one inner copy per boundary vertex).
void close_edges(CubeSet& s) {
  for (bool changed = true; changed;) {
    changed = false;
    for (int a = 0; a < 3; ++a) {
      const int b = (a + 1) % 3, c = (a + 2) % 3;
      std::array<int64_t, 3> p{};
      for (p[2] = 0; p[2] < s.n[2]; ++p[2])
        for (p[1] = 0; p[1] < s.n[1]; ++p[1])
          for (p[0] = 0; p[0] < s.n[0]; ++p[0]) {
            if (p[static_cast<std::size_t>(b)] == 0 || p[static_cast<std::size_t>(c)] == 0) continue;
            auto at = [&](int db, int dc) {
              std::array<int64_t, 3> q = p;
              q[static_cast<std::size_t>(b)] -= db;
              q[static_cast<std::size_t>(c)] -= dc;
              return q;
            };
            const auto q00 = at(1, 1), q10 = at(0, 1), q01 = at(1, 0), q11 = at(0, 0);
            const bool c00 = s.has(q00[0], q00[1], q00[2]), c10 = s.has(q10[0], q10[1], q10[2]);
            const bool c01 = s.has(q01[0], q01[1], q01[2]), c11 = s.has(q11[0], q11[1], q11[2]);
            if ((c00 && c11 && !c10 && !c01) || (c10 && c01 && !c00 && !c11)) {
              for (const auto& q : {q00, q10, q01, q11}) s.set(q[0], q[1], q[2]);
              changed = true;
            }
          }
    }
  }
}

// Adds every cube outside the set that has set cubes on both sides along some axis (a coarse gap one
// cube thick, or a single coarse cube inside the set), then closes edges again, until neither changes:
// the transition sheets of such a gap would wrap round it from all sides, at concave corners only,
// where their first positions fold too far for the optimiser to untangle.
void fill_gaps(CubeSet& s) {
  for (bool changed = true; changed;) {
    changed = false;
    for (int64_t k = 0; k < s.n[2]; ++k)
      for (int64_t j = 0; j < s.n[1]; ++j)
        for (int64_t i = 0; i < s.n[0]; ++i) {
          if (s.has(i, j, k)) continue;
          if ((s.has(i - 1, j, k) && s.has(i + 1, j, k)) || (s.has(i, j - 1, k) && s.has(i, j + 1, k)) ||
              (s.has(i, j, k - 1) && s.has(i, j, k + 1))) {
            s.set(i, j, k);
            changed = true;
          }
        }
    if (changed) close_edges(s);
  }
}

SheetRefiner::SheetRefiner(const LabelVolume& labels, int levels, SheetScheme scheme)
    : L_(labels), levels_(levels), scheme_(std::move(scheme)) {
  HEWMESH_ASSERT(scheme_.ratio == 2 || scheme_.ratio == 3, "sheet refinement: ratio must be 2 or 3");
  s0_ = 1;
  for (int k = 0; k < levels; ++k) s0_ *= scheme_.ratio;
  // Three coarse cubes of background all round (an even number of coarsest cubes first, so that slab
  // pairs are aligned the same way on every level).
  lo_ = -3 * s0_;
  for (int a = 0; a < 3; ++a) n0_[static_cast<std::size_t>(a)] = (L_.grid.dims[static_cast<std::size_t>(a)] + s0_ - 1) / s0_ + 6;
}

int64_t SheetRefiner::size(int k) const {
  int64_t s = s0_;
  for (int i = 0; i < k; ++i) s /= scheme_.ratio;
  return s;
}

CubeSet SheetRefiner::cubes(int k) const {
  int64_t f = 1;
  for (int i = 0; i < k; ++i) f *= scheme_.ratio;
  return CubeSet(size(k), lo_, {n0_[0] * f, n0_[1] * f, n0_[2] * f});
}

// The finest refined cubes (ratio voxels a side) whose voxels with a `margin`-voxel margin hold two labels.
CubeSet SheetRefiner::mixed() const {
  CubeSet m = cubes(levels_ - 1);
  const int64_t r = scheme_.ratio, g = scheme_.margin, w = r + 2 * g;
  for (int64_t k = 0; k < m.n[2]; ++k)
    for (int64_t j = 0; j < m.n[1]; ++j)
      for (int64_t i = 0; i < m.n[0]; ++i) {
        const int64_t x0 = lo_ + r * i - g, y0 = lo_ + r * j - g, z0 = lo_ + r * k - g;
        if (x0 + w <= 0 || y0 + w <= 0 || z0 + w <= 0 || x0 - 1 >= L_.grid.dims[0] || y0 - 1 >= L_.grid.dims[1] ||
            z0 - 1 >= L_.grid.dims[2])
          continue;  // all background
        const uint16_t first = label(x0, y0, z0);
        bool mix = false;
        for (int64_t z = z0; z < z0 + w && !mix; ++z)
          for (int64_t y = y0; y < y0 + w && !mix; ++y)
            for (int64_t x = x0; x < x0 + w; ++x)
              if (label(x, y, z) != first) {
                mix = true;
                break;
              }
        if (mix) m.set(i, j, k);
      }
  return m;
}

// Refined cubes per level, finest first computed: each level's set is its seeds (mixed cubes, or the
// parents of the finer level's) and their 26 neighbours, closed; so a finer level's cubes all lie in
// cubes whose neighbours are all refined, where the refinement is exact (ratio³ clean cubes).
std::vector<CubeSet> SheetRefiner::mark() const {
  std::vector<CubeSet> R;
  for (int k = 0; k < levels_; ++k) R.push_back(cubes(k));
  const int64_t r = scheme_.ratio;
  for (int k = levels_ - 1; k >= 0; --k) {
    CubeSet seeds = k == levels_ - 1 ? mixed() : cubes(k);
    if (k < levels_ - 1) {
      const CubeSet& f = R[static_cast<std::size_t>(k + 1)];
      for (int64_t z = 0; z < f.n[2]; ++z)
        for (int64_t y = 0; y < f.n[1]; ++y)
          for (int64_t x = 0; x < f.n[0]; ++x)
            if (f.in[static_cast<std::size_t>(f.index(x, y, z))]) seeds.set(x / r, y / r, z / r);
    }
    R[static_cast<std::size_t>(k)] = dilate26(seeds);
    scheme_.close(R[static_cast<std::size_t>(k)]);
  }
  return R;
}

SheetWork SheetRefiner::lattice() const {
  Work w;
  const auto& n = n0_;
  auto vid = [&](int64_t i, int64_t j, int64_t k) { return static_cast<int32_t>(i + (n[0] + 1) * (j + (n[1] + 1) * k)); };
  for (int64_t k = 0; k <= n[2]; ++k)
    for (int64_t j = 0; j <= n[1]; ++j)
      for (int64_t i = 0; i <= n[0]; ++i)
        w.x.emplace_back(static_cast<double>(lo_ + s0_ * i), static_cast<double>(lo_ + s0_ * j), static_cast<double>(lo_ + s0_ * k));
  for (int64_t k = 0; k < n[2]; ++k)
    for (int64_t j = 0; j < n[1]; ++j)
      for (int64_t i = 0; i < n[0]; ++i) {
        Hex h{};
        for (int c = 0; c < 8; ++c) {
          const auto& o = kCorner[static_cast<std::size_t>(c)];
          h[static_cast<std::size_t>(c)] = vid(i + o[0], j + o[1], k + o[2]);
        }
        w.h.push_back(h);
      }
  return w;
}

// Refines the cubes of R (one level) by three pillowing rounds, x, y, z. Each hex made remembers the
// cube of R it came from; a round's shrink sets are the cubes' slabs along its axis, slabs_per_group at a time.
void SheetRefiner::refine(Work& w, const CubeSet& R, const std::array<double, 3>& transition, int relax_iterations) const {
  const double s = static_cast<double>(R.size);
  std::array<int64_t, 3> q{};
  std::vector<int64_t> origin(w.h.size(), -1);
  int64_t found = 0;
  for (std::size_t h = 0; h < w.h.size(); ++h) {
    origin[h] = R.find(centroid(w, h), q);
    found += origin[h] >= 0;
  }
  // Every cube of R must be one hex: a clean cube of the coarser level's refinement.
  HEWMESH_ASSERT(found == R.count(), "hex sheet refinement: a cube to refine is not a single hex");
  std::vector<int32_t> group;
  const std::size_t first_new_vertex = w.x.size();
  for (int a = 0; a < 3; ++a) {
    group.assign(w.h.size(), -1);
    const int64_t div = a == 0 ? 1 : a == 1 ? R.n[0] : R.n[0] * R.n[1];
    for (std::size_t h = 0; h < w.h.size(); ++h)
      if (origin[h] >= 0)
        group[h] = static_cast<int32_t>(((origin[h] / div) % R.n[static_cast<std::size_t>(a)]) / scheme_.slabs_per_group);
    GroupPlanes planes;
    if (scheme_.planar_internal) planes = {static_cast<double>(R.lo), s * scheme_.slabs_per_group};
    pillow_round(w, origin, group, a, s / scheme_.ratio, transition[static_cast<std::size_t>(a)] * s, planes);
  }
  relax(w, R, origin, first_new_vertex, relax_iterations);
}

// Relaxes the vertices this level made in its transition cubes (cubes of R with a neighbour out of R):
// each goes to the mean of its edge neighbours, `iterations` times (Jacobi). The vertices of R's
// boundary faces (shared with the coarse cubes), of the clean cubes and of earlier levels stay.
void SheetRefiner::relax(Work& w, const CubeSet& R, const std::vector<int64_t>& origin, std::size_t first_new_vertex,
                         int iterations) const {
  if (iterations <= 0) return;  // (the octree scheme's default: nothing to set up)
  std::vector<uint8_t> transition_cube(R.in.size(), 0);
  for (int64_t k = 0; k < R.n[2]; ++k)
    for (int64_t j = 0; j < R.n[1]; ++j)
      for (int64_t i = 0; i < R.n[0]; ++i) {
        if (!R.has(i, j, k)) continue;
        bool all = true;
        for (int dz = -1; dz <= 1 && all; ++dz)
          for (int dy = -1; dy <= 1 && all; ++dy)
            for (int dx = -1; dx <= 1 && all; ++dx) all = R.has(i + dx, j + dy, k + dz);
        if (!all) transition_cube[static_cast<std::size_t>(R.index(i, j, k))] = 1;
      }
  std::vector<uint8_t> free_v(w.x.size(), 0);
  for (std::size_t h = 0; h < w.h.size(); ++h)
    if (origin[h] >= 0 && transition_cube[static_cast<std::size_t>(origin[h])])
      for (int32_t v : w.h[h])
        if (static_cast<std::size_t>(v) >= first_new_vertex) free_v[static_cast<std::size_t>(v)] = 1;
  // Vertices touching a clean cube's hex stay (they are exact).
  for (std::size_t h = 0; h < w.h.size(); ++h)
    if (origin[h] >= 0 && !transition_cube[static_cast<std::size_t>(origin[h])])
      for (int32_t v : w.h[h]) free_v[static_cast<std::size_t>(v)] = 0;
  std::vector<std::pair<int32_t, int32_t>> edges;
  for (std::size_t h = 0; h < w.h.size(); ++h) {
    if (origin[h] < 0) continue;
    for (const auto& e : kHexEdges) {
      const int32_t a = w.h[h][static_cast<std::size_t>(e[0])], b = w.h[h][static_cast<std::size_t>(e[1])];
      if (free_v[static_cast<std::size_t>(a)]) edges.emplace_back(a, b);
      if (free_v[static_cast<std::size_t>(b)]) edges.emplace_back(b, a);
    }
  }
  tbb::parallel_sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  std::vector<Vec> next = w.x;
  for (int it = 0; it < iterations; ++it) {
    for (std::size_t i = 0; i < edges.size();) {
      std::size_t j = i;
      Vec sum = Vec::Zero();
      for (; j < edges.size() && edges[j].first == edges[i].first; ++j) sum += w.x[static_cast<std::size_t>(edges[j].second)];
      next[static_cast<std::size_t>(edges[i].first)] = sum / static_cast<double>(j - i);
      i = j;
    }
    for (std::size_t i = 0; i < edges.size(); ++i) w.x[static_cast<std::size_t>(edges[i].first)] = next[static_cast<std::size_t>(edges[i].first)];
  }
}

namespace {

// Each hex's label (the voxel holding its centroid); background hexes dropped, vertices compacted,
// world millimetres, positive orientation. `lattice` gets each kept vertex's lattice position;
// `level_hexes[k]` counts the kept hexes that are exact axis-aligned cubes of ratio^k voxels.
HexMesh to_mesh(const Work& w, const SheetRefiner& ref, const LabelVolume& labels, int levels, int ratio,
                std::vector<Vec>& lattice, std::vector<int64_t>& level_hexes) {
  HexMesh m;
  std::vector<int32_t> remap(w.x.size(), -1);
  level_hexes.assign(static_cast<std::size_t>(levels + 1), 0);
  for (std::size_t h = 0; h < w.h.size(); ++h) {
    const Vec c = centroid(w, h);
    const uint16_t l = ref.label(static_cast<int64_t>(std::floor(c[0])), static_cast<int64_t>(std::floor(c[1])),
                                 static_cast<int64_t>(std::floor(c[2])));
    if (l == 0) continue;
    // An exact cube: integer corners spanning a box of equal sides (pillow hexes may list its corners
    // rotated; a box whose eight corners are its box's corners is one with integer corners at lo / hi).
    Vec lo = w.x[static_cast<std::size_t>(w.h[h][0])], hi = lo;
    bool integral = true;
    for (int32_t v : w.h[h]) {
      const Vec& p = w.x[static_cast<std::size_t>(v)];
      lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
      integral = integral && (p - p.array().round().matrix()).cwiseAbs().maxCoeff() < 1e-12;
    }
    const Vec d = hi - lo;
    bool box = integral && std::abs(d[0] - d[1]) < 1e-12 && std::abs(d[0] - d[2]) < 1e-12;
    for (int32_t v : w.h[h]) {  // every corner at a corner of the box
      const Vec& p = w.x[static_cast<std::size_t>(v)];
      for (int a = 0; a < 3; ++a) box = box && (std::abs(p[a] - lo[a]) < 1e-12 || std::abs(p[a] - hi[a]) < 1e-12);
    }
    if (box)
      for (int k = 0, s = 1; k <= levels; ++k, s *= ratio)
        if (std::abs(d[0] - s) < 1e-12) level_hexes[static_cast<std::size_t>(k)]++;
    Hex out{};
    for (int k = 0; k < 8; ++k) {
      const auto v = static_cast<std::size_t>(w.h[h][static_cast<std::size_t>(k)]);
      if (remap[v] < 0) {
        remap[v] = static_cast<int32_t>(lattice.size());
        lattice.push_back(w.x[v]);
      }
      out[static_cast<std::size_t>(k)] = remap[v];
    }
    m.hexes.push_back(out);
    m.materials.push_back(l);
  }
  const Grid& g = labels.grid;
  m.vertices.resize(lattice.size());
  for (std::size_t v = 0; v < lattice.size(); ++v)
    m.vertices[v] = g.to_world(lattice[v][0] - 0.5, lattice[v][1] - 0.5, lattice[v][2] - 0.5);
  if (g.voxel_to_world.topLeftCorner<3, 3>().determinant() < 0)
    for (auto& h : m.hexes) std::swap_ranges(h.begin(), h.begin() + 4, h.begin() + 4);
  return m;
}

// Mass-centre targets (world mm) of the vertices at voxel corners, as dual_contour_hex computes them for
// its dual vertices (padded grid point q is the cell centred on lattice corner q); others stay.
std::vector<Vec> mass_centres(const HexMesh& m, const std::vector<Vec>& lattice, const LabelVolume& labels) {
  const PaddedLabels P(labels);
  std::vector<Vec> t = m.vertices;
  for (std::size_t v = 0; v < lattice.size(); ++v) {
    std::array<int64_t, 3> q{};
    bool ok = true;
    for (int a = 0; a < 3; ++a) {
      const double r = std::round(lattice[v][a]);
      ok = ok && std::abs(r - lattice[v][a]) < 1e-12 && r >= 0 && r + 1 < static_cast<double>(P.P[static_cast<std::size_t>(a)]);
      q[static_cast<std::size_t>(a)] = static_cast<int64_t>(r);
    }
    if (!ok) continue;
    const Vec c = P.mass_centre(P.index(q[0], q[1], q[2]));
    t[v] = labels.grid.to_world(c[0] - 1, c[1] - 1, c[2] - 1);
  }
  return t;
}

}  // namespace

HexMesh sheet_refined_hex_mesh(const LabelVolume& repaired, int levels, const SheetScheme& scheme,
                               const std::array<double, 3>& transition, int relax_iterations, bool untangle,
                               const quality::OptimizeHexParams& untangling, const MeshHexParams& hp, SheetMeshStats& r,
                               const Progress& progress) {
  const core::Stopwatch t0;
  core::ProgressMeter meter(progress);
  const SheetRefiner ref(repaired, levels, scheme);
  Work w = ref.lattice();
  if (levels > 0) {
    const std::vector<CubeSet> R = ref.mark();
    for (int k = 0; k < levels; ++k) {
      r.refined_cubes.push_back(R[static_cast<std::size_t>(k)].count());
      r.cube_size.push_back(ref.size(k));
      meter.check_cancelled();
      ref.refine(w, R[static_cast<std::size_t>(k)], transition, relax_iterations);
    }
  }
  r.lattice_hexes = static_cast<int64_t>(w.h.size());
  std::vector<Vec> lattice;
  HexMesh m = to_mesh(w, ref, repaired, levels, scheme.ratio, lattice, r.level_hexes);
  r.voxel_hexes = r.level_hexes[0];
  w = Work{};
  r.hexes_before_pillow = static_cast<int64_t>(m.hexes.size());
  r.refine_seconds = t0.seconds();
  meter.check_cancelled();
  meter.report(0.15, "refined");

  // Untangle and improve the transition hexes while every interface is still among voxel cubes (only
  // the vertices of hexes below the target move, so the voxel cubes stay).
  if (untangle) quality::optimize_hex(m, untangling, &r.untangling, meter.part(0.15, 0.35));
  std::vector<Vec> targets = mass_centres(m, lattice, repaired);
  meter.check_cancelled();
  if (hp.pillow) pillow_hex(m, hp.pillowing, &r.pillowing);
  meter.check_cancelled();
  for (std::size_t v = 0; v < targets.size(); ++v)
    targets[v] = m.vertices[v] + hp.mass_centre_weight * (targets[v] - m.vertices[v]);
  // Pillow copies follow their boundary vertex (pillow hex corner k is the copy of corner k + 4), as in mesh_hex.
  if (hp.pillow && hp.move_copies) {
    const std::size_t originals = targets.size();
    targets.resize(m.vertices.size());
    for (std::size_t v = originals; v < targets.size(); ++v) targets[v] = m.vertices[v];
    for (std::size_t h = static_cast<std::size_t>(r.hexes_before_pillow); h < m.hexes.size(); ++h)
      for (int k = 0; k < 4; ++k) {
        const auto c = static_cast<std::size_t>(m.hexes[h][static_cast<std::size_t>(k)]);
        const auto v = static_cast<std::size_t>(m.hexes[h][static_cast<std::size_t>(k + 4)]);
        if (c >= originals && v < originals) targets[c] = m.vertices[c] + (targets[v] - m.vertices[v]);
      }
  } else {
    targets.resize(m.vertices.size());
    for (std::size_t v = lattice.size(); v < targets.size(); ++v) targets[v] = m.vertices[v];
  }
  if (hp.mass_centre_weight > 0) quality::move_towards(m, targets, hp.move, &r.move, meter.part(0.4, 0.6));
  if (hp.optimize) quality::optimize_hex(m, hp.optimization, &r.optimization, meter.part(0.6, 0.97));
  r.quality = core::measure_hex_quality(m);
  meter.report(1, "done");
  return m;
}

}  // namespace hewmesh::mesh::detail
