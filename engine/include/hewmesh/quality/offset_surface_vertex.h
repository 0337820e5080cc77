// offset_surface_vertex: move a surface vertex off its interface, along the interface normal, to repair
// the flat tets the smoothing cannot reach. The smoothing keeps a surface vertex on its original star
// (vertex_roles.h's constrain_position), so a tet whose bad angle sits at a nearly flat interface edge, or
// whose four vertices all lie on one gently curved interface, keeps its bad angle whatever the slides do;
// the deviation gate (max_surface_deviation) allows the interface itself to move by a fraction of an edge,
// which lifts or lowers such a tet's apex by as much. Vertex v (Surface role, no removed cap around it)
// tries v + t·n for t = ±k/steps × max_surface_deviation (k = 1..steps, n the unit area normal of its
// current star) and takes the position whose worst quality around v (smoothing_quality, the smoothing's
// gate: min(Joe–Liu, weighted biased dihedral sine)) is highest, if that is above the current worst by
// min_gain, every tet stays positive, the star stays within max_surface_deviation of the original surface
// in both directions (fan_within) and the VolumeBudget (if given) allows the material volume change; the
// offset is added to roles.shift so later slides keep it. With `curves`, a Curve vertex (where three
// materials or an interface and the boundary meet) tries the same offsets in 8 directions normal to its
// curve (the chord between its curve neighbours), all of its star's pairs held to the same gate (off by
// default).
// Connectivity is never changed.
// NotApplicable: not a Surface (or Curve) vertex, next to a removed cap, or no normal; Failed: no
// admissible gain.
#pragma once
#include <hewmesh/quality/smooth_vertices.h>
#include <hewmesh/core/tet_connectivity.h>
#include <hewmesh/quality/vertex_roles.h>

namespace hewmesh::quality {

struct OffsetSurfaceVertexParams {
  int steps = 8;                        // trial offsets per direction, evenly spaced up to the gate
  // Also curve vertices. Off by default: on a brain mesh it left more tets outside the targets than surface
  // vertices alone; runs diverge after the first pass, so a single mesh ranks the two settings only weakly.
  bool curves = false;
  double min_gain = 1e-3;               // the worst quality around v must rise by more than this
  double max_surface_deviation = 0.2;   // mm (the improver passes the smoothing's gate)
  SmoothVerticesParams quality{};       // smoothing_quality's weights (dihedral_weight, obtuse_bias)
};

core::OpOutcome offset_surface_vertex(core::TetConnectivity& mesh, VertexRoles& roles, int32_t v,
                                const OffsetSurfaceVertexParams& params, VolumeBudget* budget = nullptr);

}  // namespace hewmesh::quality
