// The parts scheme of improve_tet_mesh (ImproveTetMeshParams::parts; improve_tet_mesh.h): the mesh cut
// into slabs improved at once with their cut vertices locked (phase 1), then the bands round the cuts
// (phase 2), and the building blocks the cleanup rounds share (regions grown round seed vertices, a
// phase of parts improved at once). Results depend on the part and job counts, never on the threads.
// Private to engine/quality.
#pragma once
#include <hewmesh/progress.h>
#include <hewmesh/quality/improve_tet_mesh.h>
#include <hewmesh/tet_mesh.h>

#include <cstdint>
#include <vector>

namespace hewmesh::quality::detail {

// The number of parts the input is improved in (1: the whole mesh at once).
int improvement_parts(const TetMesh& input, const ImproveTetMeshParams& params);
// params.threads resolved (0: the hardware's), at least 1.
int improvement_threads(const ImproveTetMeshParams& params);

// Phases 1 and 2 on `parts` slabs; roles gets the input's vertex roles as the phases leave them.
// progress: phase 1 is its first 70%, phase 2 the rest.
TetMesh improve_in_parts(const TetMesh& input, const ImproveTetMeshParams& params, const SmoothVerticesParams& smooth,
                         int parts, int threads, VertexRoles& roles, ImproveTetMeshReport& rep, const Progress& progress);

// Regions grown from labelled seed vertices (seed[v] >= 0: its region): the tets with a vertex within
// rings − 1 vertex rings of a seed, regions that meet (share a tet or a vertex) merged and numbered 0..
// in order of their lowest seed label; `regions` gets their number. -1: in no region.
std::vector<int> grow_regions(const TetMesh& m, const std::vector<int32_t>& seed, int rings, int& regions);

// The tets of each job (job[t] >= 0), ascending.
std::vector<std::vector<int32_t>> tets_by_job(const std::vector<int>& job, int jobs);

// One phase: the jobs' tets extracted as parts (tet_submesh.h), improved `threads` at a time, put back
// into whole and roles; their reports merged into rep as passes of `phase` (1 parts, 2 bands, 3 cleanup).
// progress: the mean of the parts' fractions; a cancel stops every part at its next check, and the
// phase throws Error(Cancelled) once all have stopped (whole then unchanged).
void run_phase(TetMesh& whole, VertexRoles& roles, const std::vector<std::vector<int32_t>>& jobs,
               const ImproveTetMeshParams& params, const SmoothVerticesParams& smooth, int threads, int phase,
               ImproveTetMeshReport& rep, const Progress& progress);

}  // namespace hewmesh::quality::detail
