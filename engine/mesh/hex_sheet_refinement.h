// Internal to engine/mesh: refinement of a voxel-aligned lattice of cubes by sheet insertion, shared by
// mesh_hex_adaptive (3-refinement, every slab of the refined set one shrink set) and mesh_hex_octree
// (2-refinement, every pair of slabs one shrink set). Refining a set R of cubes of size s is three rounds
// of pillowing, one per axis; in round a the cubes of R are grouped by their slab index across a (divided
// by `slabs_per_group`) and each group is pillowed as its own shrink set: a group's boundary quad facing
// another group of R gets its copies s/ratio inside (so that inside R every cube is cut exactly), one on
// R's boundary `transition[a]` × s inside. Pillowing keeps a conforming mesh conforming, so whatever R
// is, the result is a conforming hex mesh; the precondition is that every group's boundary is a manifold
// without twists at every vertex (one copy per vertex and group, moved along its inward normals).
// The post-refinement pipeline (untangling, pillow_hex, move towards mass centres, optimize_hex) is the
// same for both schemes and lives here too.
#pragma once
#include <hewmesh/hex_mesh.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/core/hex_quality.h>
#include <hewmesh/quality/optimize_hex.h>
#include <hewmesh/volume.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

namespace hewmesh::mesh::detail {

// A dense set of lattice cubes of one size. Lattice coordinates are voxel-corner coordinates: voxel
// (i, j, k) is the cube [i, i+1] × [j, j+1] × [k, k+1]; cube (i, j, k) of the set is
// lo + size · ([i, i+1] × [j, j+1] × [k, k+1]).
struct CubeSet {
  int64_t size = 1, lo = 0;
  std::array<int64_t, 3> n{};
  std::vector<uint8_t> in;

  CubeSet(int64_t s, int64_t l, std::array<int64_t, 3> dims) : size(s), lo(l), n(dims) {
    in.assign(static_cast<std::size_t>(n[0] * n[1] * n[2]), 0);
  }
  int64_t index(int64_t i, int64_t j, int64_t k) const { return i + n[0] * (j + n[1] * k); }
  bool valid(int64_t i, int64_t j, int64_t k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < n[0] && j < n[1] && k < n[2];
  }
  bool has(int64_t i, int64_t j, int64_t k) const { return valid(i, j, k) && in[static_cast<std::size_t>(index(i, j, k))]; }
  void set(int64_t i, int64_t j, int64_t k) { in[static_cast<std::size_t>(index(i, j, k))] = 1; }
  int64_t count() const { return std::count(in.begin(), in.end(), uint8_t{1}); }
  // The cube holding point p, or -1 when it is outside the lattice or not in the set; `coord` gets its
  // integer coordinates.
  int64_t find(const Eigen::Vector3d& p, std::array<int64_t, 3>& coord) const {
    for (int a = 0; a < 3; ++a)
      coord[static_cast<std::size_t>(a)] = static_cast<int64_t>(std::floor((p[a] - static_cast<double>(lo)) / static_cast<double>(size)));
    if (!has(coord[0], coord[1], coord[2])) return -1;
    return index(coord[0], coord[1], coord[2]);
  }
};

CubeSet dilate26(const CubeSet& s);

// Adds the other two cubes wherever two cubes of the set meet along an edge with the two others out of
// it, until none does: then every slab of the set one cube thick has a manifold boundary.
void close_edges(CubeSet& s);

// Adds every cube outside the set that has set cubes on both sides along some axis (a coarse gap one
// cube thick), then closes edges again, until neither changes: the transition sheets of such a gap would
// wrap round it from all sides, at concave corners only, where their first positions fold too far for
// the optimiser to untangle.
void fill_gaps(CubeSet& s);

// The hexes under construction, in lattice coordinates.
struct SheetWork {
  std::vector<Eigen::Vector3d> x;
  std::vector<std::array<int32_t, 8>> h;
};

// The scheme: refinement ratio (2 or 3), how many consecutive slabs form one shrink set (2 or 1), the
// cube size of the finest refined level (ratio: it is refined to voxels), and the closure that makes a
// refined set fit the precondition above.
struct SheetScheme {
  int ratio = 3;
  int slabs_per_group = 1;
  int margin = 1;  // voxels around a finest cube that count for "mixed" (two labels)
  bool planar_internal = false;  // copies on a face between groups go s/ratio from that plane, not from the vertex
  std::function<void(CubeSet&)> close;
};

class SheetRefiner {
 public:
  SheetRefiner(const LabelVolume& labels, int levels, SheetScheme scheme);

  uint16_t label(int64_t x, int64_t y, int64_t z) const { return L_.grid.contains(x, y, z) ? L_.at(x, y, z) : 0; }
  int64_t size(int k) const;                 // cube size at level k (0 coarsest), voxels
  CubeSet cubes(int k) const;                // the empty set of level k's cubes
  std::vector<CubeSet> mark() const;         // refined cubes per level, coarsest first
  SheetWork lattice() const;                 // the coarsest cubes as hexes
  void refine(SheetWork& w, const CubeSet& R, const std::array<double, 3>& transition, int relax_iterations) const;

 private:
  CubeSet mixed() const;
  void relax(SheetWork& w, const CubeSet& R, const std::vector<int64_t>& origin, std::size_t first_new_vertex, int iterations) const;

  const LabelVolume& L_;
  int levels_;
  SheetScheme scheme_;
  int64_t s0_ = 1, lo_ = 0;
  std::array<int64_t, 3> n0_{};
};

// What the shared pipeline reports.
struct SheetMeshStats {
  std::vector<int64_t> refined_cubes, cube_size;
  int64_t lattice_hexes = 0, hexes_before_pillow = 0, voxel_hexes = 0;
  std::vector<int64_t> level_hexes;  // before pillowing: exact axis-aligned cubes of ratio^k voxels, k = 0..levels
  quality::OptimizeHexReport untangling;
  PillowHexReport pillowing;
  quality::MoveTowardsReport move;
  quality::OptimizeHexReport optimization;
  core::HexQualityReport quality;
  double refine_seconds = 0;
};

// Refines (levels, scheme), keeps the hexes of labelled voxels, then untangles, pillows, moves towards
// the mass centres and optimises as mesh_hex does. `repaired` are the labels after repair_hex_labels.
HexMesh sheet_refined_hex_mesh(const LabelVolume& repaired, int levels, const SheetScheme& scheme,
                               const std::array<double, 3>& transition, int relax_iterations, bool untangle,
                               const quality::OptimizeHexParams& untangling, const MeshHexParams& hp, SheetMeshStats& st,
                               const Progress& progress);

}  // namespace hewmesh::mesh::detail
