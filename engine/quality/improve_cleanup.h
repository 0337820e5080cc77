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

// After the crossing repair (repair_surface_crossings.h), which moves vertices back towards their reference
// positions (the improver's input, `reference`) and can so leave tets short of the targets again. before:
// whole's vertices before the repair. When the repair moved some and tets are short of the cleanup targets,
// the moved vertices are held fixed (Corner) and the cleanup (above) runs once more round the short tets,
// then the crossing repair on what that cleanup moved. The result is kept only when no crossing is left
// and fewer tets are short of the rescue bounds (as many: fewer short of the targets), else whole is as
// the repair left it. Fills rep.repair_* and, when kept, adds the round's cleanup counts and passes.
void cleanup_after_repair(TetMesh& whole, VertexRoles& roles, const std::vector<Eigen::Vector3d>& reference,
                          const std::vector<Eigen::Vector3d>& before, const ImproveTetMeshParams& params,
                          const SmoothVerticesParams& smooth, int threads, ImproveTetMeshReport& rep,
                          const Progress& progress);

}  // namespace hewmesh::quality::detail
