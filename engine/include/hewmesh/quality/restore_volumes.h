// restore_volumes: give every material of a tet mesh back its reference volume by small offsets of its
// surface vertices along their normals, so that the quality improvement's interface moves (which slide
// vertices along the original piecewise-linear interface and so change the volumes at its creases) no
// longer spend a volume budget that never comes back. The offsets are those of the GHO flow's volume
// correction (engine/flow/volume_correction.h, whose volume_offsets solves the same equations): each
// interface patch (the Surface vertices of one material pair, or of one material and the outside) moves by
// s_P along its vertices' unit normals n_i, which changes V_a by +s_P·G_P and V_b by −s_P·G_P to first
// order (G_P = Σ_{i∈P} |∂V_a/∂x_i|, from the tets of a around i); the s_P are the minimum-norm solution
// for the residuals V_ref − V. Each vertex offset is kept only if every tet around it stays positive, the
// worst quality around it (min(Joe–Liu, weighted biased dihedral sine), smoothing_quality) does not fall
// below min(its value before, keep_above), and its star stays within max_surface_deviation of the original
// surface (fan_within, both directions). That last gate is taken once per call, not per offset: a vertex
// may move only if its star is within max_surface_deviation − c at the start (c = max_offset_fraction ×
// max_surface_deviation) and by at most c in all in one call; every point of a surface triangle then moves
// by at most c (a convex combination of its vertices' moves), and a triangle that moves has a vertex that
// checked it, so the gate holds for every star at the end. The exact volume change of every kept offset is measured, and
// rounds repeat (the rejected vertices left out) until every material is within `tolerance` or nothing
// moves. Kept offsets are added to roles.shift, so later surface moves slide on the offset star instead
// of projecting the restored volume away. Curve and corner vertices and vertices next to a removed cap
// (whose star is no longer the current surface) do not move; interior vertices cannot change a volume.
//
// Input: mesh (positive tets), its roles (classify_vertices), reference volumes indexed by material (as
// VolumeBudget::reference). Connectivity is never changed; moved vertices are not stamped (the offsets
// are a small fraction of the deviation gate and never lower a bad tet).
#pragma once
#include <hewmesh/quality/smooth_vertices.h>
#include <hewmesh/core/tet_connectivity.h>
#include <hewmesh/progress.h>
#include <hewmesh/quality/vertex_roles.h>

#include <cstdint>
#include <vector>

namespace hewmesh::quality {

struct RestoreVolumesParams {
  double tolerance = 1e-4;            // relative per material: stop when every |V − V_ref| / V_ref is below
  int max_rounds = 4;                 // linearised solves (each followed by exact volumes)
  double max_surface_deviation = 0.2; // mm, the smoothing's gate (the caller passes its own)
  // An offset may lower the worst quality around its vertex only while that stays at or above keep_above
  // (tets that good are far from every target: Joe–Liu 0.3, 20°, 150°); below it, never.
  double keep_above = 0.5;
  // Per call, no vertex moves by more than this fraction of max_surface_deviation (restoring a fraction of
  // a percent of a material's volume takes offsets far smaller than that).
  double max_offset_fraction = 0.1;
  double dihedral_weight = SmoothVerticesParams{}.dihedral_weight;  // the gate's quality, as smoothing_quality
  double obtuse_bias = SmoothVerticesParams{}.obtuse_bias;
};

struct RestoreVolumesReport {
  int rounds = 0;
  int64_t moved = 0, rejected = 0;    // vertex offsets kept / refused by a gate (summed over rounds)
  double drift_before = 0, drift_after = 0;  // max over materials of |V − V_ref| / V_ref
  double max_offset = 0;              // mm, the largest single offset kept
  double seconds = 0;
};

// progress: only its cancellation is used, checked between the rounds and during each round's dry run
// (Error(Cancelled); offsets already kept stay).
RestoreVolumesReport restore_volumes(core::TetConnectivity& mesh, VertexRoles& roles, const std::vector<double>& reference,
                                     const RestoreVolumesParams& params = {}, const Progress& progress = {});

}  // namespace hewmesh::quality
