// Interface smoothing and tet quality improvement after meshing, and their JSON reports, shared by
// `hewmesh smooth`, `hewmesh improve`, `hewmesh mesh --flow/--improve` and run_pipeline: the engine calls
// with a surface flow chosen by the device policy (device_policy.h: surface_flow), the checks that make
// a result safe to write, and the report sections. No algorithms here.
#pragma once
#include <hewmesh/flow/smooth_hex_interfaces.h>
#include <hewmesh/flow/smooth_interfaces.h>
#include <hewmesh/hex_mesh.h>
#include <hewmesh/mesh/dual_contour_tet.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/progress.h>
#include <hewmesh/quality/improve_tet_mesh.h>
#include <hewmesh/core/tet_quality.h>
#include <hewmesh/tet_mesh.h>
#include <hewmesh/volume.h>

#include <hewmesh/segment/head_topology.h>

#include <nlohmann/json.hpp>

#include <map>
#include <vector>

namespace hewmesh::pipeline {

// Smooths m's interfaces in place (flow::smooth_interfaces_with / smooth_hex_interfaces_with) with the
// surface flow `flow`. Then progress.check_cancelled() (Error(Cancelled)); any element left inverted is
// Error(Internal), thrown before the caller writes anything.
flow::SmoothInterfacesReport smooth_tet_mesh(TetMesh& m, const flow::SmoothInterfacesParams& p, const flow::SurfaceFlowFn& flow,
                                             const Progress& progress = {});
flow::SmoothHexInterfacesReport smooth_hex_mesh(HexMesh& m, const flow::SmoothHexInterfacesParams& p, const flow::SurfaceFlowFn& flow,
                                                const Progress& progress = {});

// A tet mesh made from labels and then smoothed or improved, about to be written, must not overlap
// itself (dual contouring gives an embedded one; the smoothing and the improver repair what they push
// through each other): Error(Internal) naming the crossing pairs (tet_intersections_failure) otherwise.
void require_embedded(const TetMesh& m, const std::string& what);

// Hex meshing with the interfaces smoothed while meshing (flow::mesh_hex_smoothed) by `flow`; r and sr
// (may be null) get the meshing and smoothing reports. The same checks as smooth_hex_mesh.
HexMesh mesh_hex_smoothed_on(const flow::SurfaceFlowFn& flow, const LabelVolume& labels, const mesh::MeshHexParams& p,
                             const flow::SmoothHexInterfacesParams& sp, mesh::MeshHexReport* r,
                             flow::SmoothHexInterfacesReport* sr, const Progress& progress = {});

// Report sections: per-material volumes before/after, displacements, steps, times, inverted (seconds:
// the caller's wall time of the smoothing; the same keys for tet and hex meshes, the other kind's at 0) ...
nlohmann::json smooth_report_json(const flow::SmoothInterfacesReport& r, double seconds);
nlohmann::json smooth_report_json(const flow::SmoothHexInterfacesReport& r, double seconds);
// ... tet quality with its three histograms ...
nlohmann::json tet_quality_report_json(const core::TetQualityReport& q);
// ... and before/after quality, operations per pass, interface Hausdorff, volumes, seconds.
nlohmann::json improve_report_json(const quality::ImproveTetMeshReport& r);

// The labels on a grid `step` voxels coarser (mesh::downsample_labels, a majority vote keeping each
// label's volume where it can), as hewmesh mesh --step and hewmesh run --mesh-step mesh them; the input
// itself when step is 1. On anisotropic voxels the step is per axis (mesh::isotropic_steps: cells of step
// × the finest spacing, as near cubes as whole voxels allow). Throws Error(InvalidInput) when an axis has
// fewer voxels than its step.
LabelVolume meshing_grid(const LabelVolume& input, int step);

// The meshing grid of a head model's labels (hewmesh run --head, hewmesh mesh --head): meshing_grid, then,
// when step > 1 and the labels have a skull or scalp (not a brain-only model, where the rules would wrap
// the brain in a skull the image lacks), the head's rules enforced again at that resolution
// (segment::enforce_head_topology with `rules`: the majority vote can thin a layer away) and each tissue's volume
// brought back to the labels' under the same rules (mesh::balance_label_volumes: the rules' one-cell
// layers overstate skull and CSF by a third on a 3 mm grid). report (optional) gets "head_topology" and
// "volume_balance" (absent when not done).
LabelVolume head_meshing_grid(const LabelVolume& input, int step, const segment::HeadTopologyParams& rules,
                              nlohmann::json* report = nullptr);

// Meshing on a coarser grid (downsample_labels): each material's voxel count and voxel volume taken
// from `source`, the labels before the downsampling, so that reports compare the mesh with the input.
void use_source_voxels(std::vector<mesh::MaterialStats>& materials, const LabelVolume& source);

// The flow's per-material volume targets (flow::GhoFlowParams::target_volumes) that take a mesh of
// `grid` (the meshing grid) to the volumes of `source`, the labels before the downsampling: every label
// but 0 that both have, in mm³, each within max_change (a fraction) of its grid volume, so that no
// interface is pushed further than a mesh of that grid can follow (the head CT's one-cell CSF 13% over
// and its small WM 19% short: the whole way left its tets at 6°).
std::map<uint16_t, double> source_volume_targets(const LabelVolume& source, const LabelVolume& grid, double max_change);

}  // namespace hewmesh::pipeline
