// dual_contour_tet: a conforming multi-material tetrahedral mesh of a label volume by dual contouring
// (paper section 3; Zhang et al. 2005, Zhang & Qian 2012), on the uniform grid of voxel centres.
//
// Grid points are voxel centres carrying labels. Each cell (2×2×2 voxel centres) has a dual vertex: its
// centre, or for a boundary cell optionally pulled towards the mass centre of its material-change-edge
// midpoints (mass_centre_weight). For every grid face, i.e. every dual edge between the two cells' dual
// vertices c, c', and every grid edge (a, b) of that face: an interior edge gives the diamond tet
// (a, b, c, c') and a material change edge gives the two pyramid halves (a, m, c, c') and (m, b, c, c')
// about its midpoint m, so the diamond/pyramid of an edge is its four tets, one per surrounding face.
// The material boundary therefore lies halfway between voxel centres and, with dual vertices at cell
// centres, each material is exactly the union of its voxels (volume = voxel count × voxel volume).
//
// Topology ambiguities (the only places where a union of voxels is not a 2-manifold):
//  * a face whose diagonal corners share a label the other two lack is "bridged": that label connects
//    through the face centre f, the other two corners' quadrants are pulled away from f to points g on
//    their diagonals (the higher label wins a two-label checkerboard, so both cells agree);
//  * a cell in which, after bridging, some material's part of the cell boundary is not a disk (it is
//    disconnected, or its complement is) cannot be coned from one centre. The boundary triangles of the
//    fewest corners that must leave the centre (whole components of one label, detail::choose_core) are
//    instead extruded inwards to a scaled copy (prisms keep each material's part a product of its
//    boundary patch with an interval) and one core material fills the cones to those copies; every other
//    triangle keeps its own label's cone from the centre.
// Faces next to either kind are split at f so both sides share the same triangles. The result is
// conforming, positively oriented and each material's boundary is a closed 2-manifold (check_tet_mesh).
//
// Input: labels (0 = background, not meshed unless mesh_background). Output vertices are in world mm
// (grid.to_world); the volume outside the grid counts as an unmeshed outside, so materials touching the
// grid border are closed by the border. Throws Error(InvalidInput) for an empty grid or a constant volume.
#pragma once
#include <hewmesh/progress.h>
#include <hewmesh/tet_mesh.h>
#include <hewmesh/volume.h>

#include <cstdint>
#include <vector>

namespace hewmesh::mesh {

struct DualContourTetParams {
  bool mesh_background = false;     // also mesh label 0
  double mass_centre_weight = 0.0;  // 0: dual vertex at the cell centre (voxel-exact volumes); 1: the
                                    // paper's mass centre. Cells whose move would flatten a tet below
                                    // min_volume_ratio of its centred volume keep the centre.
  double min_volume_ratio = 0.2;
  double bridge_fraction = 0.3;     // g sits this fraction of the way from f towards its corner
  double core_radius = 0.35;        // inner copy of an ambiguous cell's boundary, relative to the cell
};

struct MaterialStats {
  uint16_t material = 0;
  int64_t voxels = 0;
  int64_t elements = 0;
  double volume = 0;        // mm³ of the mesh
  double voxel_volume = 0;  // voxels × voxel volume, mm³
};

// One material of an adaptive mesh (dual_contour_tet_adaptive.h): the size asked and got, and its tets.
struct TissueSizeStats {
  uint16_t material = 0;
  double size_asked = 0;    // mm, from params.size (its own or the default); 0: none asked
  int level_cap = 0;        // its leaves are at most 2^level_cap voxels a side
  double leaf_edge = 0;     // the size got: 2^level_cap × the grid's largest spacing, mm
  bool clamped = false;     // size_asked is below one voxel (the largest spacing): leaves of one voxel
  int coarsest_level = -1;  // the coarsest leaf of it in the mesh (-1: none, only DC voxels)
  int64_t tets = 0;
  double mean_edge = 0, max_edge = 0;  // mm, over its tets' six edges (an edge once per tet it is in)
};

struct DualContourTetReport {
  int64_t vertices = 0, tets = 0;
  int64_t bridged_faces = 0;        // ambiguous faces
  int64_t cored_cells = 0;          // ambiguous cells meshed with a core
  int64_t lifted_corners = 0;       // of their corners, those whose triangles are lifted off the centre
  int64_t relaxed_cells = 0;        // boundary cells whose dual vertex moved towards the mass centre
  int64_t recentred_cells = 0;      // of those, put back at the centre to keep tets positive
  std::vector<MaterialStats> materials;  // meshed materials, ascending
  double seconds = 0;
  // Adaptive meshes only (dual_contour_tet_adaptive.h):
  int64_t dc_voxels = 0;                 // voxels meshed exactly as the uniform mesher (ambiguities)
  int64_t dc_tets = 0;                   // the tets in them
  int64_t cored_tets = 0;                // of those, the tets inside cored cells (cones from their centres, prisms)
  int64_t kuhn_cells = 0, coned_cells = 0;  // meshed octree leaves split into 5 tets (no new point) / coned from the centre
  int64_t corner_coned_cells = 0;           // leaves coned from a corner over their other three faces, or
                                            // from a face centre over the other five
  int64_t corner_coned_tets = 0, coned_tets = 0;  // the tets in those and in the centre-coned leaves
  std::vector<int64_t> cells_per_level;  // meshed octree leaves of 2^level voxels per side
  std::vector<int64_t> tets_per_level;   // the tets in them
  std::vector<TissueSizeStats> tissue_sizes;  // per meshed material, ascending
};

// progress: the stages in turn; cancellation checked between them (Error(Cancelled), no output).
TetMesh dual_contour_tet(const LabelVolume& labels, const DualContourTetParams& params = {},
                         DualContourTetReport* report = nullptr, const Progress& progress = {});

}  // namespace hewmesh::mesh
