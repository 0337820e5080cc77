// The pass loop of improve_tet_mesh (improve_tet_mesh.h) on one opened mesh — the whole input, or a part
// (tet_submesh.h) with its locked vertices — and the quality summary each pass ends with.
// Private to engine/quality.
#pragma once
#include <hewmesh/core/tet_connectivity.h>
#include <hewmesh/progress.h>
#include <hewmesh/quality/improve_tet_mesh.h>

namespace hewmesh::quality::detail {

// The passes, then the last volume restoration. `before` is the quality the first pass's progress is
// judged against; check_passes runs check_tet_mesh after each pass (Error(Internal) on a violation).
// Fills rep's passes, totals, stop reason and final restoration (not its before/after quality, interface
// deviation or seconds). progress: the passes done of params.max_passes, with each pass's worst
// quality; cancellation is checked between local operations (Error(Cancelled), mesh left consistent
// but partly improved).
void run_improvement(core::TetConnectivity& mesh, VertexRoles& roles, const ImproveTetMeshParams& params,
                     const SmoothVerticesParams& smooth, const ImprovePassReport& before, bool check_passes,
                     ImproveTetMeshReport& rep, const Progress& progress);

// The pass's quality summary (r.tets, bad_tets, joe_liu_min, dihedral_min/max) over the tets with no locked
// vertex (vertex_roles.h: on a part, the tets at its cut are left to the bands, so they must not hold the
// part's progress check back).
void measure_pass(const core::TetConnectivity& mesh, const VertexRoles& roles, const ImproveTetMeshParams& params,
                  ImprovePassReport& r);

// Adds the per-operation counts c (a pass's or a whole run's) to total.
template <class Totals, class Counts>
void add_counts(Totals& total, const Counts& c) {
  for (auto [t, x] : {std::pair{&total.flip_23, c.flip_23}, {&total.flip_32, c.flip_32}, {&total.flip_44, c.flip_44},
                      {&total.edge_removal_5plus, c.edge_removal_5plus}, {&total.edge_split, c.edge_split},
                      {&total.smoothing, c.smoothing}, {&total.cap_removal, c.cap_removal},
                      {&total.cap_relabel, c.cap_relabel}, {&total.interface_flip, c.interface_flip},
                      {&total.surface_offset, c.surface_offset}}) {
    t->attempts += x.attempts;
    t->successes += x.successes;
  }
}

}  // namespace hewmesh::quality::detail
