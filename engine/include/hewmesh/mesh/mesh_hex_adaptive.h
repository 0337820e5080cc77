// mesh_hex_adaptive: a conforming multi-material all-hex mesh of a label volume that is voxel-fine at
// every material interface and coarser (3^levels voxels a side) inside the materials (`hewmesh mesh
// --type hex --adaptive --adaptive-scheme sheets`).
//
// Scheme chosen (and why not the hybrid octree of Hu & Zhang 2016b): 3-refinement of a coarse voxel-aligned lattice,
// done by sheet insertion instead of a table of transition templates. Refining a set R of cubes of size s
// into cubes of size s/3 is three rounds of pillowing (Mitchell & Tautges 1995), one per axis: in round a
// every slab of R one cube thick across axis a is pillowed as its own shrink set. Inside R the two
// pillow layers of each slab (thickness s/3) cut every cube into three along a, so after three rounds
// every cube of R whose 26 neighbours are in R is 27 cubes; in the cubes along R's boundary the pillow
// sheets bend round inside R and form the transition, and the cubes outside R are untouched. Pillowing
// keeps a conforming hex mesh conforming whatever the shrink set (each new hex is glued to a face that
// existed), so no transition template can be missing or mismatched: the 3-refinement templates of
// Schneiders (1996) and Ito, Shih & Soni (2009) are exactly what these sheets make, but here they need
// not be tabulated, and the only precondition is that each slab's boundary is a manifold (no two of
// its cubes meet along an edge only; R is closed under that). The hybrid octree needs polyhedral cells
// and a dual step we would have to build from scratch; this reuses the uniform pipeline unchanged
// where it matters, at the interfaces.
//
// Marking (from the finest level up): a cube of 3 voxels is mixed when its voxels and the voxels face-,
// edge- or corner-adjacent to it carry more than one label; the cubes of 3 refined to voxels are the
// mixed ones and their 26 neighbours; at each coarser level the cubes refined are the parents of the
// finer level's and their 26 neighbours; each set is then closed (two cubes around an edge on a diagonal
// only gain the other two) and loses its one-cube gaps (a cube outside with set cubes on both sides
// along an axis joins: transitions wrapped round such a gap fold at concave corners only). So every transition lies in a cube that is one material with a one-voxel
// margin, and every material interface is among whole voxel cubes exactly as in dual_contour_hex.
// Geometry: inside R each pillow copy moves s/3 off its slab's face, so the cubes there are exact; a
// copy on R's boundary moves `transition` × s along each of its inward normals (x, y, z rounds;
// decreasing, so that each later sheet lies between the boundary and the earlier one). Those first
// positions fold at some concave corners of R, so the vertices each level made in R's boundary cubes
// are then relaxed (relax_iterations Jacobi steps to the mean of their edge neighbours; the vertices of
// R's boundary faces, of clean cubes and of coarser levels stay); then optimize_hex (`untangling`,
// target 0.3, 40 passes) untangles and improves the transition hexes while every interface is still
// among voxel cubes (only vertices of hexes below target move), before pillowing.
//
// Pipeline: repair_hex_labels (the uniform mesher's manifold repair, volume-neutral), the refinement
// above on a lattice padded by three coarse cubes of background, each hex given the label of the voxel
// holding its centroid, background hexes dropped; then, as mesh_hex: pillow_hex at every material
// boundary, interface vertices (and their pillow copies) moved towards their mass centres as far as
// quality allows, optimize_hex. Volumes: voxel cubes and whole coarse cubes of one label, so the
// repaired voxel volumes exactly before the move (whose volume guard keeps each material within 1%).
// mesh_background is refused (the mesh boundary would be the padded lattice's). Throws
// Error(InvalidInput) as dual_contour_hex and for levels outside [0, 4].
#pragma once
#include <hewmesh/hex_mesh.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/progress.h>
#include <hewmesh/volume.h>

#include <array>
#include <cstdint>
#include <vector>

namespace hewmesh::mesh {

struct MeshHexAdaptiveParams {
  MeshHexParams hex;   // repair, pillowing, move and optimisation as in the uniform pipeline
  int levels = 2;      // coarsest cube 3^levels voxels a side; 0 gives the uniform voxel mesh
  std::array<double, 3> transition{0.45, 0.3, 0.15};  // boundary sheet thickness per round, × cube size
  int relax_iterations = 100;  // Jacobi smoothing steps of each level's transition vertices
  bool untangle = true;        // optimise the transition hexes before pillowing (see above)
  quality::OptimizeHexParams untangling{0.3, 40};
};

struct MeshHexAdaptiveReport {
  DualContourHexReport contour;         // repair counts and the input's per-material voxel counts
  std::vector<int64_t> refined_cubes;   // per level, coarsest first: cubes refined by 3
  std::vector<int64_t> cube_size;       // per level: cube size in voxels
  int64_t lattice_hexes = 0;            // after refinement, background included
  int64_t hexes_before_pillow = 0;      // after dropping background
  int64_t voxel_hexes = 0;              // of those, voxel cubes
  quality::OptimizeHexReport untangling;  // the transition hexes, before pillowing
  PillowHexReport pillowing;
  quality::MoveTowardsReport move;
  quality::OptimizeHexReport optimization;
  core::HexQualityReport quality;
  double refine_seconds = 0, seconds = 0;
};

// progress as mesh_hex_octree's.
HexMesh mesh_hex_adaptive(const LabelVolume& labels, const MeshHexAdaptiveParams& params = {},
                          MeshHexAdaptiveReport* report = nullptr, const Progress& progress = {});

}  // namespace hewmesh::mesh
