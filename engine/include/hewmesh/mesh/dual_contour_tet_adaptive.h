// dual_contour_tet_adaptive: a conforming multi-material tetrahedral mesh of a label volume on a 2:1
// balanced octree of voxels, fine (one voxel) at material interfaces and coarse (up to 2^max_level voxels
// a side) inside materials, with the same material interfaces as the uniform dual_contour_tet.
//
// What was chosen and why. With its dual vertices at the cell centres (mass_centre_weight 0) the uniform
// dual-contouring mesh of dual_contour_tet.h is, away from topology ambiguities, exactly the union of each
// material's voxels: its tets can be cut at the voxel faces and interfaces are voxel faces. An octree of
// *cells* (the Zhang et al. route, one dual vertex per leaf) must keep every cell that an interface crosses
// at the finest level; on the BrainWeb phantom those are 43% of the meshed cells and hold more than half of
// the uniform tets, so it cannot reach even 2x. This mesher instead builds the octree on the *voxels*, the
// dual cells of the grid points: leaves are aligned blocks of 2^k voxels of one label, and it
// tetrahedralises the leaves (the primal form of the same staircase interface):
//  * "DC voxels" -- the pulled corners of an ambiguous (bridged) face, whose voxels hold the bridge wedge of
//    another material, and the eight voxels of an ambiguous (cored) cell -- get exactly the uniform
//    mesher's tets: its pyramids, diamonds, wedges, prisms and core cones, cut at the voxel faces that
//    they share with other leaves and whole between two DC voxels. So each material boundary is the
//    uniform mesh's closed 2-manifold there;
//  * every other leaf is a single-material cube whose faces are cut into "atoms" (the faces of the smaller
//    leaf on either side; 2:1 balance makes that at most four per face). An atom with no vertex on its
//    edges but its corners is split by its min-to-max diagonal, otherwise (a hanging octree corner, a
//    uniform edge point f, or a DC voxel's face centre) it is fanned from its centre to every vertex on its
//    edges. A leaf whose six faces are single diagonal-split atoms is cut into the 6 Kuhn tets (which have
//    exactly those diagonals), else it is coned from its centre. Both sides of an atom triangulate it
//    alike, so the mesh is conforming; all tets are positive because leaves are convex and the cone apex
//    is interior.
// So each material's region, volume and interface surfaces equal the uniform mesh's (tests compare the
// volumes and every interface's area); only the triangles differ: an interface voxel face is two
// triangles instead of four, and an interface between two coarse leaves is the same plane in larger ones.
// The finest level is always one voxel (the uniform interface resolution), so there is no min level.
//
// Input as dual_contour_tet; params.dc.mass_centre_weight must be 0 (moved dual vertices would leave
// the voxels); max_level in 0..12. Throws Error(InvalidInput) for bad input or parameters.
#pragma once
#include <hewmesh/mesh/dual_contour_tet.h>

namespace hewmesh::mesh {

struct AdaptiveTetParams {
  DualContourTetParams dc;  // mesh_background, bridge_fraction, core_radius as the uniform mesher
  int max_level = 5;        // coarsest leaf: 2^max_level voxels a side (0: every voxel is a leaf)
};

TetMesh dual_contour_tet_adaptive(const LabelVolume& labels, const AdaptiveTetParams& params = {},
                                  DualContourTetReport* report = nullptr);

}  // namespace hewmesh::mesh
