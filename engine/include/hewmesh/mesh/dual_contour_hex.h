// dual_contour_hex: a conforming multi-material hexahedral mesh of a label volume by dual contouring
// (paper section 3; Zhang et al. 2010), on the uniform grid of voxel centres.
//
// Grid points are voxel centres carrying labels. Each cell (2×2×2 voxel centres) has a dual vertex: its
// centre, or for a boundary cell the centre moved by mass_centre_weight towards the mass centre of its
// material-change-edge midpoints. Every grid point is interior (the volume is padded by an unmeshed
// outside layer, as in dual_contour_tet) and gives one hex of the eight surrounding cells' dual vertices
// with that grid point's material, so neighbouring materials share their interface quads exactly.
//
// Topology: a material's boundary is a closed 2-manifold unless two of its voxels touch only along an
// edge or at a corner (a 2×2 face with the material on one diagonal only, or a 2×2×2 cell in which the
// material's voxels or the others' are not face-connected). A cell is also "twisted" for a material when
// its boundary quads there face both ways along one axis; pillowing cannot then place the centre
// vertex's inner copy inside all of its pillow hexes. With repair on, such voxels are relabelled: in each
// offending cell one voxel of the other labels is given the offending material (the one with fewest
// same-label face neighbours) or, when none may change, one of its voxels takes its most common other
// neighbour label; each voxel changes at most four times, so repair ends, and cells near each change are
// re-examined. Repair alone moves volume (thin layers break up into non-manifold spots that it removes: on
// a brain segmentation at 2 and 3 mm it took a sizeable share of the CSF), so with keep_volumes the labels
// that grew then give voxels back to their face
// neighbours of the labels that shrank, one voxel at a time and only where every cell around it stays
// manifold and untwisted, until each label has its input count or no such voxel is left. A configuration that cannot be resolved (or is left after max_repair_sweeps) is an
// Error(InvalidInput) naming the voxel (x, y, z) and material; with repair off the first one is.
// Forbidden contacts: a voxel that repair or rebalancing relabels to l must not then share a face with
// a voxel of a label that `forbidden` pairs with l (tissues that a field solver needs kept apart, such
// as the head rules of segment/head_tissues.h). Repair takes the first of: a neighbour that may take
// the material, one of the material's voxels that may take another neighbour label, a cell fill that
// creates no such face; only when none exists does it fall back to the unconstrained choice (reported
// as forbidden_fallbacks). Rebalancing never makes such a face.
//
// Dual vertices moved towards mass centres can flatten hexes. With keep_positive, a moved vertex of any
// hex whose scaled Jacobian falls to min_scaled_jacobian or below goes back to its cell centre, until no
// hex does (centred, every hex is a voxel cube). Output vertices are in world mm (grid.to_world), hexes
// positively oriented (hex_mesh.h) also for left-handed voxel_to_world. Label 0 is not meshed unless
// mesh_background. Throws Error(InvalidInput) for an empty grid or a constant volume.
#pragma once
#include <hewmesh/core/material_contacts.h>
#include <hewmesh/hex_mesh.h>
#include <hewmesh/mesh/dual_contour_tet.h>  // MaterialStats
#include <hewmesh/volume.h>

#include <cstdint>
#include <vector>

namespace hewmesh::mesh {

struct DualContourHexParams {
  bool mesh_background = false;     // also mesh label 0
  double mass_centre_weight = 1.0;  // 0: voxel cubes (exact volumes); 1: the paper's mass centres
  bool keep_positive = true;        // recentre moved vertices of hexes at or below min_scaled_jacobian
  double min_scaled_jacobian = 0.0;
  bool repair = true;               // relabel voxels of non-manifold configurations
  bool repair_twists = true;        // also relabel twisted ones (see above), so that pillowing can place
                                    // every inner copy inside its pillow hexes
  int max_repair_sweeps = 1000;
  bool keep_volumes = true;         // after repair, relabel further voxels so that every label keeps
                                    // its input voxel count where the topology allows (see above)
  std::vector<core::MaterialPair> forbidden;  // label pairs the relabelling must not bring face to face
};

struct DualContourHexReport {
  int64_t vertices = 0, hexes = 0;
  int64_t repaired_voxels = 0;      // voxels relabelled to make every material's boundary manifold
  int64_t rebalanced_voxels = 0;    // further voxels relabelled to give each label back its input count
  int64_t forbidden_fallbacks = 0;  // repairs that found no choice keeping the forbidden pairs apart
  int64_t moved_vertices = 0;       // dual vertices moved towards their mass centre
  int64_t recentred_vertices = 0;   // of those, put back at the centre to keep hexes positive
  std::vector<MaterialStats> materials;  // meshed materials, ascending (voxels of the input, before repair)
  double seconds = 0;
};

// The labels dual_contour_hex meshes: the input after repair (and, with keep_volumes, rebalancing), on
// the same grid. The report gets repaired_voxels, rebalanced_voxels, the input's per-material voxel
// counts (materials; elements and volume 0) and seconds. For meshers that build their own hexes on the
// repaired voxels (mesh_hex_adaptive). Same errors as dual_contour_hex.
LabelVolume repair_hex_labels(const LabelVolume& labels, const DualContourHexParams& params = {},
                              DualContourHexReport* report = nullptr);

// mass_centres, when given, receives each vertex's full mass-centre position (world mm, weight 1), for
// stages that move vertices there later (after pillowing, see quality::move_towards).
HexMesh dual_contour_hex(const LabelVolume& labels, const DualContourHexParams& params = {},
                         DualContourHexReport* report = nullptr, std::vector<Eigen::Vector3d>* mass_centres = nullptr);

}  // namespace hewmesh::mesh
