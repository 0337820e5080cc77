// The cleanup and rescue rounds of improve_tet_mesh (ImproveTetMeshParams::cleanup_*, rescue_*;
// improve_tet_mesh.h): up to cleanup_rounds times, the regions of band_rings vertex rings round the tets
// still short of the cleanup targets improved again from a fresh schedule, several at once (as jobs of
// twice the parts, so the result does not depend on the threads); then, only while tets are short of the
// rescue bounds, one more such round with the smoothing's interface deviation gate widened by
// rescue_deviation_scale. Private to engine/quality.
#pragma once
#include <hewmesh/progress.h>
#include <hewmesh/quality/improve_tet_mesh.h>
#include <hewmesh/tet_mesh.h>

namespace hewmesh::quality::detail {

// Improves whole in place; fills rep's cleanup_*, rescue_* and the rounds' passes (phase 3).
// progress: the rounds done; cancellation as run_phase's.
void cleanup(TetMesh& whole, VertexRoles& roles, const ImproveTetMeshParams& params, const SmoothVerticesParams& smooth,
             int threads, ImproveTetMeshReport& rep, const Progress& progress);

}  // namespace hewmesh::quality::detail
