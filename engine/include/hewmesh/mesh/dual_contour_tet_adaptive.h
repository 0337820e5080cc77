// dual_contour_tet_adaptive: a conforming multi-material tetrahedral mesh of a label volume on a 2:1
// balanced octree of voxels, fine (one voxel) at material interfaces and coarse (up to 2^max_level voxels
// a side) inside materials, with the same material interfaces as the uniform dual_contour_tet.
//
// What was chosen and why. With its dual vertices at the cell centres (mass_centre_weight 0) the uniform
// dual-contouring mesh of dual_contour_tet.h is, away from topology ambiguities, exactly the union of each
// material's voxels: its tets can be cut at the voxel faces and interfaces are voxel faces. An octree of
// *cells* (the Zhang et al. route, one dual vertex per leaf) must keep every cell that an interface crosses
// at the finest level, which on brain segmentations is a large share of the cells and of the tets. This
// mesher instead builds the octree on the *voxels* (voxel_octree.h), the
// dual cells of the grid points: leaves are aligned blocks of 2^k voxels of one label, and it
// tetrahedralises the leaves (the primal form of the same staircase interface):
//  * "DC voxels" -- the pulled corners of an ambiguous (bridged) face, whose voxels hold the bridge wedge of
//    another material, and the voxels of an ambiguous (cored) cell that its core reaches (all but the one
//    opposite a single lifted corner, which is a plain cone there and left to the octree) -- get the uniform mesher's
//    regions: its pyramids, diamonds, wedges, prisms and core cones, cut at the voxel faces that they
//    share with other leaves and whole between two DC voxels. So each material boundary is the uniform
//    mesh's closed 2-manifold there. Fewer tets fill the same regions: a voxel face none of whose four
//    grid faces is split is two cones on the atom diagonal (not four fan pyramids), and a cored cell's
//    boundary triangle that is not lifted is one cone from the cell centre (prism and cone merged),
//    subdivided only at vertices that have an inner copy, so that it matches the prisms beside it; a grid
//    face beside a cored cell with no lifted corner on it is left unsplit (pyramids and diamonds, not
//    cones from both sides);
//  * every other leaf is a single-material cube whose faces are cut into "atoms" (the faces of the smaller
//    leaf on either side; 2:1 balance makes that at most four per face). An atom with no vertex on its
//    edges but its corners is split by the diagonal of the alternating 5-tet cube split (through its
//    lowest corner when the cube of its size above it has an even index sum, else the other one),
//    otherwise (a hanging octree corner or a uniform edge point f on its edges) it is fanned from one of its
//    polygon's vertices into n - 2 triangles: from a corner whose two edges carry no point (the diagonal's
//    ends first), else from its first edge point; only a DC voxel's face, whose centre the uniform tets
//    use, is fanned from its centre. A leaf whose six faces are single plain atoms is cut into 5 tets (a
//    central tet and four corner tets, which have exactly those diagonals); one whose three faces at some
//    corner A are single atoms fanned from A (a plain atom is a fan from both ends of its diagonal) is the
//    union of the cones from A over its other three faces (the corner with the fewest triangles there is
//    taken), or from the centre X of a face all of whose triangles have X as a vertex (four plain atoms
//    always make such a pinwheel; so does a DC voxel's face fanned from its centre) over its other five
//    faces, whichever has fewer tets; any other is coned from its centre. Both sides of an atom
//    triangulate it alike, so the mesh is conforming; all tets are positive because leaves are convex and
//    every apex is off the faces it is coned to. A coarse leaf with finer leaves beyond all six faces is
//    split before meshing (its eight children are no more tets than its cones).
// So each material's region, volume and interface surfaces equal the uniform mesh's (tests compare the
// volumes and every interface's area); only the triangles differ: an interface voxel face is two
// triangles instead of four, and an interface between two coarse leaves is the same plane in larger ones.
// The finest level is always one voxel (the uniform interface resolution), so there is no min level.
//
//
// Per-tissue size (params.size, tissue_sizes.h). A size S mm for material L caps L's leaves: a block of L
// is a leaf only up to 2^k voxels a side with k the largest level ≤ max_level such that 2^k · h ≤ S,
// where h is the grid's largest spacing (compared to 1 ppm, as NIfTI stores spacings in float32; so with anisotropic voxels no leaf edge along any axis exceeds
// S; along the finer axes the leaves are shorter than S). A size below one voxel (S < h) gives k = 0,
// leaves of one voxel, and is reported as clamped. Materials without a size take default_size, and
// without that max_level alone. Interfaces and volumes are unaffected: the octree is built on the same
// DC voxels and balanced 2:1 after the caps (balance only splits, so the caps still hold and the size
// grades by at most a factor of 2 per leaf), and any such octree meshes to the uniform interfaces.
// The bound that holds on the tets: a leaf's tets are cones inside it (or its 5-tet split), and a DC
// voxel's tets join voxel centres, corners and face points of at most two face-adjacent voxels, no
// farther apart than a voxel's diagonal; so each edge of a tet of L is at most the diagonal of a leaf
// of level k, 2^k · sqrt(hx² + hy² + hz²) ≤ √3 · 2^k · h ≤ √3 · max(S, h) (hx, hy, hz the spacings).
//
// Input as dual_contour_tet; params.dc.mass_centre_weight must be 0 (moved dual vertices would leave
// the voxels); max_level in 0..12; every size and default_size positive and finite (default_size 0: none),
// one size per material. Throws Error(InvalidInput) for bad input or parameters, naming the value.
#pragma once
#include <hewmesh/mesh/dual_contour_tet.h>
#include <hewmesh/mesh/tissue_sizes.h>

namespace hewmesh::mesh {

// Peak memory of `hewmesh mesh --adaptive` (tets, no flow): a part per voxel of the meshing grid, whatever
// the tets (the octree's classes and states, the padded labels and the corner-vertex table of the
// doubled grid, 8 int32 per voxel), and a part per tet. Fitted to two runs (peak RSS, /usr/bin/time):
// ch2bet's labels, 7.3 M padded voxels, 6.1 M tets, 590 MB; nested balls 320³, 32.8 M voxels, 5.5 M tets,
// 1.78 GB: 47.5 bytes per voxel and 39.7 per tet.
inline constexpr double kAdaptiveMeshBytesPerVoxel = 48;
inline constexpr double kAdaptiveMeshBytesPerTet = 40;

struct AdaptiveTetParams {
  DualContourTetParams dc;  // mesh_background, bridge_fraction, core_radius as the uniform mesher
  int max_level = 5;        // coarsest leaf: 2^max_level voxels a side (0: every voxel is a leaf)
  TissueSizes size;         // per-material leaf size caps in mm (none: max_level alone)
};

// report->tissue_sizes: per meshed material, the size asked and got and its tets' edge lengths.
// progress: the steps in turn; cancellation checked between them and while the leaves are meshed
// (Error(Cancelled), no output).
TetMesh dual_contour_tet_adaptive(const LabelVolume& labels, const AdaptiveTetParams& params = {},
                                  DualContourTetReport* report = nullptr, const Progress& progress = {});

}  // namespace hewmesh::mesh
