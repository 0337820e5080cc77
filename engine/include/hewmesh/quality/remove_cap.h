// remove_cap: removing a bad boundary cap, or moving a bad interface cap to the other side. A cap is a tet with two faces on the outer boundary (against
// no tet); its bad angle sits at the boundary edge ab the two faces share, where neither flips nor interior
// splits can reach. Removing it exposes its two other faces acd and bcd as boundary faces. Applied only when
//   - the tet is bad: Joe–Liu below below_joe_liu, or a dihedral angle outside [min_dihedral, max_dihedral];
//   - the boundary stays a closed 2-manifold and every vertex stays used: exactly two of its faces are on
//     the boundary, ab is in no other tet (so it goes away), cd is on no surface face (every tet around it
//     is of the cap's material m, its ring closed), so both exposed faces have a neighbour of m (each
//     vertex's m-surface link loses an ear or a triangle with one boundary edge, so it stays one fan);
//   - its outer faces are no faces an earlier cap exposed (no chains: every cap's record stays on the surface);
//   - the material's accumulated volume change stays within the VolumeBudget (moves back towards 0 allowed);
//   - the exposed faces stay within max_surface_deviation (mm, both directions) of the reference surface
//     (the removed faces and the original stars of the vertices, surface_deviation.h's cap_deviation).
// The same on a two-material interface: a tet of material m with two faces against tets of one material m2
// (ab inside m2 but for the cap) and two against m is relabelled m2, with the same conditions (cd inside
// m) and both materials' volume budgets; the interface then runs over acd and bcd.
// An applied removal or relabelling is recorded in roles.caps so later vertex moves are gated on the exposed faces too.
// NotApplicable: not a cap, not bad, or the topology conditions fail; Failed: the volume or deviation gate.
#pragma once
#include <hewmesh/quality/smooth_vertices.h>
#include <hewmesh/core/tet_connectivity.h>
#include <hewmesh/quality/vertex_roles.h>

namespace hewmesh::quality {

struct RemoveCapParams {
  double below_joe_liu = 0.3;
  double min_dihedral = 20, max_dihedral = 150;  // degrees
  // Also interface caps (relabelling). Off by default: on a brain mesh it spent the volume budget early
  // (most relabels in the first pass) and ended no better than boundary caps alone.
  bool interfaces = false;
};

enum class CapKind { Boundary, Interface };

// kind (optional): which kind of cap t is, set whenever the outcome is not NotApplicable.
core::OpOutcome remove_cap(core::TetConnectivity& mesh, VertexRoles& roles, int32_t t, const RemoveCapParams& params,
                     double max_surface_deviation, VolumeBudget* budget = nullptr, CapKind* kind = nullptr);

}  // namespace hewmesh::quality
