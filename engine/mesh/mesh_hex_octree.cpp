// mesh_hex_octree: 2-refinement of a voxel lattice by sheet insertion, pairs of slabs as shrink sets
// (the octree's pairing), then the uniform pipeline's pillowing, move and optimisation. See the header;
// the refinement machinery is shared with mesh_hex_adaptive (hex_sheet_refinement.h).
#include "hex_sheet_refinement.h"

#include <hewmesh/error.h>
#include <hewmesh/mesh/mesh_hex_octree.h>
#include <hewmesh/core/stopwatch.h>


namespace hewmesh::mesh {
namespace {

// Octants of the 2×2×2 cubes round a lattice vertex: bit 0 +x, bit 1 +y, bit 2 +z.
bool face_connected(unsigned mask) {
  if (mask == 0) return true;
  unsigned seen = mask & (~mask + 1), grown = seen;
  do {
    seen = grown;
    for (unsigned o = 0; o < 8; ++o)
      if (seen >> o & 1u)
        for (unsigned b = 1; b < 8; b <<= 1) grown |= (mask >> (o ^ b) & 1u) << (o ^ b);
  } while (grown != seen);
  return seen == mask;
}

// A shrink set whose octants round a vertex are `mask` has a boundary there that pillowing can take
// (one copy moved along its inward normals) when the set and its complement are both face-connected
// and no axis sees the boundary face both ways (a cube with its +d face open and another with its
// −d face open: the copy would have to move both ways).
bool pillowable(unsigned mask) {
  if (mask == 0 || mask == 255) return true;
  if (!face_connected(mask) || !face_connected(~mask & 255u)) return false;
  for (unsigned b = 1; b < 8; b <<= 1) {
    bool up = false, down = false;
    for (unsigned o = 0; o < 8; ++o) {
      if (o & b) continue;
      const bool lo = mask >> o & 1u, hi = mask >> (o | b) & 1u;
      up = up || (lo && !hi);
      down = down || (!lo && hi);
    }
    if (up && down) return false;
  }
  return true;
}

// Adds cubes until every pair of slabs (along each axis) of the set is pillowable at every vertex: at a
// vertex inside a pair (odd coordinate along its axis) the 2×2×2 block is tested and filled; at one on
// a pair's outer face each of the two half-blocks is tested as its pair's part and filled on its own.
void close_pairs(detail::CubeSet& s) {
  std::array<bool, 256> ok{};
  for (unsigned m = 0; m < 256; ++m) ok[m] = pillowable(m);
  for (bool changed = true; changed;) {
    changed = false;
    for (int a = 0; a < 3; ++a) {
      const unsigned abit = 1u << a;
      std::array<int64_t, 3> v{};
      for (v[2] = 1; v[2] < s.n[2]; ++v[2])
        for (v[1] = 1; v[1] < s.n[1]; ++v[1])
          for (v[0] = 1; v[0] < s.n[0]; ++v[0]) {
            unsigned mask = 0;
            for (unsigned o = 0; o < 8; ++o)
              if (s.has(v[0] - 1 + (o & 1), v[1] - 1 + (o >> 1 & 1), v[2] - 1 + (o >> 2 & 1))) mask |= 1u << o;
            if (mask == 0 || mask == 255) continue;
            const bool inside_pair = v[static_cast<std::size_t>(a)] % 2 == 1;
            for (unsigned side = 0; side < (inside_pair ? 1u : 2u); ++side) {
              unsigned part = 0;  // the octants of this pair
              for (unsigned o = 0; o < 8; ++o)
                if (inside_pair || ((o & abit) != 0) == (side == 1)) part |= 1u << o;
              if (ok[mask & part]) continue;
              for (unsigned o = 0; o < 8; ++o)
                if (part >> o & 1u) s.set(v[0] - 1 + (o & 1), v[1] - 1 + (o >> 1 & 1), v[2] - 1 + (o >> 2 & 1));
              changed = true;
              mask |= part;
            }
          }
    }
  }
}

// Grows the set until its complement is a union of 2×2×2 blocks of cubes at odd offsets (cube indices
// 2i+1 and 2i+2 on each axis): then every face of the set's boundary lies in the middle of a pair of
// slabs, so no concave edge of the set lies on a plane between two pairs, where the first copies of one
// round would cross the next round's exact sheets.
bool odd_blocks(detail::CubeSet& s) {
  bool changed = false;
  for (int64_t k = -1; k < s.n[2]; k += 2)
    for (int64_t j = -1; j < s.n[1]; j += 2)
      for (int64_t i = -1; i < s.n[0]; i += 2) {
        bool any = false, all = true;
        for (int o = 0; o < 8; ++o) {
          const int64_t x = i + (o & 1), y = j + (o >> 1 & 1), z = k + (o >> 2 & 1);
          if (!s.valid(x, y, z)) continue;
          const bool h = s.has(x, y, z);
          any = any || h;
          all = all && h;
        }
        if (!any || all) continue;
        for (int o = 0; o < 8; ++o)
          if (s.valid(i + (o & 1), j + (o >> 1 & 1), k + (o >> 2 & 1))) s.set(i + (o & 1), j + (o >> 1 & 1), k + (o >> 2 & 1));
        changed = true;
      }
  return changed;
}

}  // namespace

HexMesh mesh_hex_octree(const LabelVolume& labels, const MeshHexOctreeParams& params, MeshHexOctreeReport* report,
                        const Progress& progress) {
  const core::Stopwatch t0;
  if (params.levels < 0 || params.levels > 5)
    fail(ErrorKind::InvalidInput, "octree hex meshing: levels must be in [0, 5] (coarsest cube 2^levels voxels)");
  // margin 0 would let transition cubes touch interfaces: their pillowed, moved neighbours then drop to
  // SJ 0.11 and even invert on random blobs.
  if (params.margin < 1 || params.margin > 2) fail(ErrorKind::InvalidInput, "octree hex meshing: margin must be 1 or 2");
  if (params.hex.contour.mesh_background)
    fail(ErrorKind::InvalidInput, "octree hex meshing: mesh_background is not supported (label 0 is the outside)");
  const auto& tr = params.transition;
  if (!(tr[0] < 0.5 && tr[0] > tr[1] && tr[1] > tr[2] && tr[2] > 0))
    fail(ErrorKind::InvalidInput, "octree hex meshing: transition thicknesses must decrease (x > y > z > 0) and x < 0.5");
  if (params.relax_iterations < 0) fail(ErrorKind::InvalidInput, "octree hex meshing: relax_iterations must be >= 0");
  if (!(params.hex.mass_centre_weight >= 0 && params.hex.mass_centre_weight <= 1))
    fail(ErrorKind::InvalidInput, "octree hex meshing: mass_centre_weight must be in [0, 1]");
  MeshHexOctreeReport r;
  const LabelVolume repaired = repair_hex_labels(labels, params.hex.contour, &r.contour);
  detail::SheetScheme scheme;
  scheme.ratio = 2;
  scheme.slabs_per_group = 2;
  scheme.margin = params.margin;
  scheme.planar_internal = true;
  int64_t added = 0;
  const bool odd = params.odd_blocks;
  scheme.close = [&added, odd](detail::CubeSet& s) {
    const int64_t before = s.count();
    for (int64_t last = -1; last != s.count();) {
      last = s.count();
      close_pairs(s);
      detail::fill_gaps(s);
      if (odd) odd_blocks(s);
    }
    added += s.count() - before;
  };
  detail::SheetMeshStats st;
  HexMesh m = detail::sheet_refined_hex_mesh(repaired, params.levels, scheme, params.transition, params.relax_iterations,
                                             params.untangle, params.untangling, params.hex, st, progress);
  r.refined_cubes = std::move(st.refined_cubes);
  r.cube_size = std::move(st.cube_size);
  r.lattice_hexes = st.lattice_hexes;
  r.hexes_before_pillow = st.hexes_before_pillow;
  r.voxel_hexes = st.voxel_hexes;
  r.level_hexes = std::move(st.level_hexes);
  r.transition_hexes = r.hexes_before_pillow;
  for (int64_t n : r.level_hexes) r.transition_hexes -= n;
  r.closure_cubes = added;
  r.untangling = st.untangling;
  r.pillowing = st.pillowing;
  r.move = st.move;
  r.optimization = st.optimization;
  r.quality = std::move(st.quality);
  r.refine_seconds = st.refine_seconds + r.contour.seconds;
  r.seconds = t0.seconds();
  if (report) *report = std::move(r);
  return m;
}

}  // namespace hewmesh::mesh
