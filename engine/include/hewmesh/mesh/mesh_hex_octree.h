// mesh_hex_octree: a conforming multi-material all-hex mesh of a label volume on a 2:1 graded octree of
// the voxel lattice: voxel cubes at every material interface, cubes of 2, 4, … 2^levels voxels inside the
// materials, each level's cubes refined by 2 into the next (`hewmesh mesh --type hex --adaptive
// --adaptive-scheme octree`).
//
// What it is, exactly: not the hybrid-octree dual of Hu & Zhang (2016b) / Zhang, Liang & Xu (2013)
// (polyhedral transition cells split so that every grid point has eight cells, then one hex per grid
// point), but its primal counterpart by sheet insertion. 2-refining a set R of cubes of size s is three
// rounds of pillowing (Mitchell & Tautges 1995), one per axis; in round a the cubes of R are grouped in
// pairs of slabs across a (slab indices 2m and 2m+1 of the level's lattice) and every pair is pillowed as
// its own shrink set. Inside R each pair gets one sheet s/2 inside each of its two outer faces, so every
// cube there is cut in two along a (after three rounds: 8 exact children); along R's boundary the sheets
// bend round inside R's boundary cubes and form the 2:1 transition — the dual sheets of the octree's
// pairing rule: the extra sheets a refined region needs close up in pairs, which is why refinement by 2
// (impossible within one coarse cube, by parity) works here. The coarse cubes outside R are
// not touched; pillowing keeps a conforming mesh conforming, so no transition can be missing.
//
// Marking (finest level first): a cube of 2 voxels is mixed when its voxels and the voxels within
// `margin` of it carry more than one label; the cubes of 2 refined to voxels are the mixed ones and their
// 26 neighbours; each coarser level refines the parents of the finer level's cubes and their 26
// neighbours (so each level's cubes lie in exactly refined cubes: the octree is 2:1 graded with one
// buffer cube per level). Each set is then closed, repeatedly until nothing changes:
//  * every pair of slabs must have a manifold, untwisted boundary at every vertex (the pillowing's
//    precondition: one copy per vertex and pair, moved along its inward normals); where a vertex's
//    2×2×2 cubes in a pair are not face-connected, their complement is not, or the pair's boundary there
//    faces both ways along an axis, the pair's cubes of that block are added;
//  * one-cube gaps are filled (as in mesh_hex_adaptive);
//  * (odd_blocks) the complement must be a union of 2×2×2 blocks of cubes at odd offsets, so that every
//    face of the set's boundary lies in the middle of a pair: a concave edge of the set on a plane
//    between two pairs folds there (the first copies of one round land beyond the next round's exact
//    sheets); without it brain-sized inputs get inverted hexes.
// So every material interface is among whole voxel cubes exactly as in dual_contour_hex, and the
// transitions lie in single-material cubes.
//
// Geometry: a copy on a face between two pairs goes s/2 from that pair plane (not from the vertex, which
// an earlier round's concave-corner copy may have moved off it), one on R's boundary `transition[a]` × s
// along each inward normal (x, y, z rounds, decreasing, below 1/6 so that a concave corner's copy stays
// inside the exact sheets of the later rounds, so that the first positions invert no hex). Then optimize_hex (`untangling`, target 0.3) improves the transition
// hexes; Jacobi relaxation of the transition vertices (relax_iterations, as in mesh_hex_adaptive) is
// off by default because it folds these transitions. repair_hex_labels' labels are then pillowed
// (pillow_hex), moved towards their mass centres and optimised as in mesh_hex. Volumes: voxel cubes and
// whole coarse cubes of one label, so the repaired voxel volumes exactly before the move (whose guard
// keeps each material within 1%).
//
// What it gives (docs/method/adaptive_hex.md): fewer hexes than uniform where materials are large
// compared with the voxels; on brains, where most voxels touch another label, about as many as uniform
// (bench_hex_adaptive_bound bounds any scheme with voxel-cube interfaces). mesh_background is refused;
// levels outside [0, 5], margin outside [1, 2] and bad transitions are Error(InvalidInput).
#pragma once
#include <hewmesh/hex_mesh.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/progress.h>
#include <hewmesh/volume.h>

#include <array>
#include <cstdint>
#include <vector>

namespace hewmesh::mesh {

struct MeshHexOctreeParams {
  MeshHexParams hex;   // repair, pillowing, move and optimisation as in the uniform pipeline
  int levels = 3;      // coarsest cube 2^levels voxels a side; 0 gives the uniform voxel mesh
  int margin = 1;      // voxels round a 2-cube that make it mixed, 1 or 2 (see docs/method/adaptive_hex.md for 0)
  bool odd_blocks = true;  // grow each refined set until its complement is made of odd-offset 2x2x2 blocks
  std::array<double, 3> transition{0.15, 0.1, 0.05};  // boundary sheet thickness per round, × cube size (< 1/6)
  int relax_iterations = 0;    // Jacobi smoothing steps of each level's transition vertices (they fold it)
  bool untangle = true;        // optimise the transition hexes before pillowing
  quality::OptimizeHexParams untangling{0.3, 40};
};

struct MeshHexOctreeReport {
  DualContourHexReport contour;         // repair counts and the input's per-material voxel counts
  std::vector<int64_t> refined_cubes;   // per level, coarsest first: cubes refined by 2
  std::vector<int64_t> cube_size;       // per level: cube size in voxels
  int64_t lattice_hexes = 0;            // after refinement, background included
  int64_t hexes_before_pillow = 0;      // after dropping background
  int64_t voxel_hexes = 0;              // of those, voxel cubes
  // Of hexes_before_pillow: exact axis-aligned cubes of 2^k voxels (k = 0..levels; the grading levels);
  // the rest are transition hexes.
  std::vector<int64_t> level_hexes;
  int64_t transition_hexes = 0;
  int64_t closure_cubes = 0;            // cubes added by the pairs' manifold closure and gap filling, all levels
  quality::OptimizeHexReport untangling;  // the transition hexes, before pillowing
  PillowHexReport pillowing;
  quality::MoveTowardsReport move;
  quality::OptimizeHexReport optimization;
  core::HexQualityReport quality;
  double refine_seconds = 0, seconds = 0;
};

// progress: the refinement levels, the untangling, the move and the optimisation in turn; cancellation is
// checked between and inside them (Error(Cancelled), no output).
HexMesh mesh_hex_octree(const LabelVolume& labels, const MeshHexOctreeParams& params = {},
                        MeshHexOctreeReport* report = nullptr, const Progress& progress = {});

}  // namespace hewmesh::mesh
