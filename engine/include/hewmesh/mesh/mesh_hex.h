// mesh_hex: the hex meshing pipeline of the paper's sections 3 and 4 as one call — uniform dual
// contouring (dual_contour_hex, voxel-cube geometry), pillowing (pillow_hex), moving interface and
// boundary vertices, each with its pillow copies, towards their mass centres as far as quality allows
// (quality::move_towards, by mass_centre_weight of the way; no corner falls below the corner quality
// min(SJ, 3/κ) = 0.3 there unless it started below), and optimisation of the minimum scaled Jacobian
// (quality::optimize_hex); then the quality summary. Each stage's report is kept. Volumes: repair is
// made volume-neutral (DualContourHexParams::keep_volumes) and the move towards the mass centres gives
// back what it takes beyond 1% per material (MoveTowardsParams::max_volume_change). Going further towards
// the mass centres smooths the boundary more but shrinks thin materials.
//
// progress: the stages in turn (contouring, pillowing, the targets, the move's rounds, the optimisation's
// passes); cancellation is checked between them and inside the long ones (Error(Cancelled), no output).
#pragma once
#include <hewmesh/hex_mesh.h>
#include <hewmesh/progress.h>
#include <hewmesh/mesh/dual_contour_hex.h>
#include <hewmesh/mesh/pillow_hex.h>
#include <hewmesh/core/hex_quality.h>
#include <hewmesh/quality/optimize_hex.h>
#include <hewmesh/volume.h>

#include <Eigen/Core>
#include <functional>
#include <vector>

namespace hewmesh::mesh {

struct MeshHexParams {
  DualContourHexParams contour;        // its mass_centre_weight is ignored (cubes first, see below)
  bool pillow = true;
  PillowHexParams pillowing;
  double mass_centre_weight = 0.25;    // how far towards the mass centres boundary vertices go, [0, 1]
  bool move_copies = true;            // pillow copies move by the same displacement as their vertex
  quality::MoveTowardsParams move;
  // Optional: where the interface and boundary vertices should go instead of (mass_centre_weight of the
  // way to) their mass centres, e.g. their GHO-smoothed positions (flow/smooth_hex_interfaces.h:
  // hex_flow_targets). Called once on the pillowed mesh, before the move, with the mass-centre targets
  // of the original (dual-contouring) vertices, which it may overwrite (it must keep their number); the
  // move then goes all the way to these targets as far as quality allows, copies following their vertex.
  // `progress` is the targets' share of mesh_hex's progress.
  std::function<void(const HexMesh& pillowed, std::vector<Eigen::Vector3d>& targets, const Progress& progress)>
      interface_targets;
  int move_rounds = 1;                 // quality::move_towards_in_rounds
  bool optimize = true;
  quality::OptimizeHexParams optimization;
};

struct MeshHexReport {
  DualContourHexReport contour;
  PillowHexReport pillowing;
  quality::MoveTowardsReport move;
  quality::OptimizeHexReport optimization;
  core::HexQualityReport quality;
  // Of the original vertices with a target (interface and boundary vertices): how far they moved from
  // their dual-contouring (voxel-cube) positions and how far from their targets they ended (after the
  // move and the optimisation), mm.
  int64_t targeted_vertices = 0;
  double displacement_rms = 0, displacement_max = 0, target_gap_rms = 0, target_gap_max = 0;
  double targets_seconds = 0;  // in interface_targets
  double seconds = 0;
};

HexMesh mesh_hex(const LabelVolume& labels, const MeshHexParams& params = {}, MeshHexReport* report = nullptr,
                 const Progress& progress = {});

}  // namespace hewmesh::mesh
