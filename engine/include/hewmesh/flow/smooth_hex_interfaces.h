// GHO smoothing of a hex mesh's material interfaces and outer boundary (the quad version of
// smooth_interfaces.h). Each interface quad (kept once, oriented out of the larger label; boundary quads of
// non-background hexes as {m, 0}) is split into two triangles (a, b, c), (a, c, d) for the flow, which is
// evaluated on those triangles; the quads' vertices are the triangles' vertices.
//
// Default (gated_move): the flow's positions are targets, not positions. The interface vertices and
// the interior vertices next to exactly one interface vertex (pillow copies, which follow their vertex's
// displacement) move towards them by quality::move_towards_in_rounds (move_rounds rounds, each move kept
// only if no corner it touches falls below min(SJ, 3/κ) = 0.3 unless it was already lower; for gho and
// gho-iso the move's volume guard keeps every material within move.max_volume_change of its volume
// before), then the scaled-Jacobian optimisation (optimize). No hex is flattened on the way, so thin
// pillowed layers keep their quality; vertices a gate stops stay short of the flow's surface (the
// report's target_gap_*).
//
// gated_move = false: every interface vertex goes to its flow position; interior vertices relax
// (relax_sweeps) towards their edge neighbours' centroid, a move accepted only if no incident hex's
// smallest corner Jacobian drops below min(its value before, min_volume_fraction × its input value)
// (halved up to 4 times); surface vertices of a hex still inverted are pulled back towards their input
// positions; for gho and gho-iso (preserve_volume) the per-material hex volumes are then restored by
// minimum-norm normal offsets of the interface patches (as correct_volumes, a few rounds, each move
// accepted only if no hex drops below min(its value, min_volume_fraction × its input value)), since the
// pull-back is not volume preserving. This can leave near-flat hexes on thin layers.
//
// Topology never changes. inverted counts hexes with a corner Jacobian ≤ 0. progress gets the flow's
// steps and the move's rounds; its cancellation is checked at each of them (Error(Cancelled), the mesh
// then partly moved).
#pragma once
#include <hewmesh/flow/smooth_interfaces.h>
#include <hewmesh/hex_mesh.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/progress.h>
#include <hewmesh/volume.h>

#include <functional>

namespace hewmesh::flow {

struct SmoothHexInterfacesParams : InterfaceSmoothingParams {
  // The scaled-Jacobian optimisation after the flow (quality/optimize_hex.h: interior vertices free,
  // single-surface vertices in their tangent plane, never lowering the worst corner). The feature angle is
  // wider than optimize_hex's default: the smoothed surface's quads turn more than the voxel surface's.
  bool optimize = true;
  quality::OptimizeHexParams optimize_params{.feature_angle = 60};
  // The quality-gated move to the flow's positions (see above) instead of moving every interface vertex,
  // relaxing the interior and pulling back what inverted.
  bool gated_move = true;
  int move_rounds = 4;
  quality::MoveTowardsParams move{};
  // mesh_hex_smoothed only, volume-preserving flows: after the optimisation each material's hex volume is
  // restored to its voxels' (the labels meshed) by minimum-norm normal offsets of the interface patches
  // (a few Newton rounds), a vertex moving only if no hex's corner quality min(SJ, 3/κ) falls below
  // min(its value, restore_min_quality), as in the gated move.
  bool restore_voxel_volumes = true;
  double restore_min_quality = 0.32;
};

struct SmoothHexInterfacesReport : InterfaceSmoothingReport {
  double quality_before_optimize = 0, quality_after_optimize = 0;  // worst scaled Jacobian around the optimisation
  int64_t optimize_moves = 0;
  // The quality-gated move of the interface and boundary vertices to their flow positions: how many had a
  // target (pillow copies included), reached it, got part of the way; how far the interface vertices moved
  // from their input positions and how far from the flow's surface they ended (mm, rms and max over the
  // interface vertices); the interfaces' mean angle between adjacent triangles (surface_mean_angle,
  // degrees) before the flow, on the flow's surface and at the end.
  int64_t targets = 0, targets_reached = 0, targets_partly = 0;
  double moved_rms = 0, moved_max = 0, target_gap_rms = 0, target_gap_max = 0;
  double interface_angle_before = 0, interface_angle_flow = 0, interface_angle_after = 0;
};

// A surface flow (smooth_surface, smooth_surface_float, gpu::smooth_surface_gpu): moves the surface's
// vertices in place, reporting to and checking the given Progress.
using SurfaceFlowFn = std::function<GhoFlowReport(SurfaceMesh&, const GhoFlowParams&, const Progress&)>;

InterfaceSurface extract_hex_interfaces(const HexMesh& mesh);
SmoothHexInterfacesReport smooth_hex_interfaces(HexMesh& mesh, const SmoothHexInterfacesParams& params = {},
                                                const Progress& progress = {});
// The same with a ready-made surface flow (the GPU driver plugs in here).
SmoothHexInterfacesReport smooth_hex_interfaces_with(HexMesh& mesh, const SmoothHexInterfacesParams& params,
                                                     const SurfaceFlowFn& flow, const Progress& progress = {});

// Targets for mesh::MeshHexParams::interface_targets: runs `flow` on the interface surface of `mesh`
// (extract_hex_interfaces; a pillowed dual-contouring mesh, i.e. the voxel surface) and sets targets[v]
// to the smoothed position of every interface or boundary vertex v < targets.size() (the original
// vertices; pillow copies are appended after them and follow in mesh_hex). The hex mesh itself is not
// changed. With `report`, also the surface's mean angle before and after the flow (surface_mean_angle).
struct HexFlowTargetsReport {
  GhoFlowReport surface;
  double angle_before = 0, angle_after = 0;
};
void hex_flow_targets(const HexMesh& mesh, const GhoFlowParams& params, const SurfaceFlowFn& flow,
                      std::vector<Eigen::Vector3d>& targets, HexFlowTargetsReport* report = nullptr,
                      const Progress& progress = {});

// Smoothness of a triangulated interface surface: the mean angle between the normals of two triangles
// sharing an edge, over the edges inside one patch (both triangles of the same material pair), degrees.
// A voxel surface is about 34° (90° at each step, 0° on flat parts and across quad diagonals).
double surface_mean_angle(const SurfaceMesh& surface);

// GHO-smoothed hex meshing (the paper's section 4 for hexes): mesh::mesh_hex with its interface and
// boundary vertices sent to their positions after `flow` on the pillowed voxel-cube interfaces
// (hex_flow_targets) instead of towards their mass centres, in move_rounds = 4 rounds (unless
// params.move_rounds > 1 already) so that the two sides of a thin pillowed layer advance together, each
// move gated at corner quality min(SJ, 3/κ) ≥ 0.3 and by the per-material volume guard, then the
// scaled-Jacobian optimisation (of the hexes below min(its target, 0.35)). Unlike smooth_hex_interfaces
// on a finished mesh (move everything, then repair what inverted), no hex is ever flattened below the
// gate, so thin layers keep their quality. The vertices a gate stops stay short of the smooth surface
// (the report says how far). Only the shared part of `smooth` is used (flow); the report's optimize_*,
// targets*, moved_*, target_gap_* and interface_angle_* fields are filled, volume_before is the pillowed
// voxel mesh's, volume_restored counts the vertex moves of the final restoration to the voxels' volumes
// (restore_voxel_volumes), inverted counts hexes with a corner Jacobian ≤ 0 at the end. progress as
// mesh::mesh_hex's, the flow taking its share.
HexMesh mesh_hex_smoothed(const LabelVolume& labels, mesh::MeshHexParams params, const SmoothHexInterfacesParams& smooth,
                          const SurfaceFlowFn& flow, mesh::MeshHexReport* mesh_report,
                          SmoothHexInterfacesReport* smooth_report, const Progress& progress = {});
}  // namespace hewmesh::flow
