// split_edge: vertex insertion by edge splitting (in the spirit of Stellar's vertex insertion, Klingner &
// Shewchuk 2007). The n tets (a, b, u_i, u_{i+1}) around an edge ab interior to one material are each cut
// in two at a new vertex m, (m, b, u_i, u_{i+1}) and (a, m, u_i, u_{i+1}); m starts at the midpoint (every
// half is positive there) and is then placed by the smoothing (smooth_vertices.h: ε descent and max-min
// ascent; m is an interior vertex, so it moves freely). This gives a thin layer of one material whose
// vertices all lie on its interfaces (a sulcus of CSF, a sheet of grey matter) a free vertex to improve
// with, where no swap can help.
//
// Preconditions and gates: every tet around ab must have the same material and every face (a, b, u) two
// tets (ab is on no interface or boundary face, so the interfaces and every material volume are kept
// exactly); the new worst smoothing quality (smoothing_quality) must exceed the ring's old worst by
// min_gain and the new worst Joe–Liu must not be lower than the old. Otherwise the mesh and the roles are
// left as they were (NotApplicable / Failed): the trial is smoothed off the mesh (smooth_new_vertex, the
// same arithmetic as smoothing m in it), so a dropped one costs no tet replacements and leaves every tet
// slot and incidence list as it was. Trials that are very unlikely to pass are cut short (see
// min_midpoint_ratio and give_up_margin). The new vertex gets the next index (roles extended with it).
#pragma once
#include <hewmesh/quality/smooth_vertices.h>
#include <hewmesh/core/tet_connectivity.h>
#include <hewmesh/quality/vertex_roles.h>

#include <cstdint>
#include <vector>

namespace hewmesh::quality {

struct SplitEdgeParams {
  double min_gain = 1e-4;  // required increase of the worst smoothing quality among the touched tets
  int smoothing_rounds = 3;  // smooth_vertex calls placing the new vertex
  // Trials not worth smoothing (Failed at once): with the new vertex at the midpoint the worst half is below
  // min_midpoint_ratio (a factor) × the ring's old worst smoothing quality; or after the first round the
  // worst is still more than give_up_margin (smoothing-quality units) short of the gate. Trials cut by either
  // test almost never pass the gate, so cutting them saves their smoothing.
  // Default 0.7: fewer, better-placed new vertices than a lower ratio, so the mesh grows less and every later
  // pass has less to do, at about the same final quality after the improver's rescue round
  // (improve_tet_mesh.h). Not a free knob: on a brain mesh other ratios left a few tets with needle faces on
  // feature curves, which neither the cleanup nor the rescue reach.
  double min_midpoint_ratio = 0.7;
  double give_up_margin = 0.01;
  // For the improver's split pass (improve_tet_mesh.cpp): whether the other tets around an edge whose
  // smoothed trial was dropped are still tried in the same pass. Off: they wait for the next pass, as when
  // a dropped trial moved them to new tet slots and so out of the pass's queue (how the trials were made
  // before smooth_new_vertex). On gave better worst angles and Joe–Liu on a brain mesh, but a larger mesh
  // and more improver time; off by default for the time and the size.
  bool revisit_rings = false;
};

// new_tets: the tets made (Applied); dropped: appended with the tets around ab when a smoothed trial was
// dropped (Failed after smoothing; not for the trials refused before it).
core::OpOutcome split_edge(core::TetConnectivity& mesh, VertexRoles& roles, int32_t a, int32_t b, const SplitEdgeParams& params,
                     const SmoothVerticesParams& smooth, std::vector<int32_t>* new_tets = nullptr,
                     std::vector<int32_t>* dropped = nullptr);

}  // namespace hewmesh::quality
