// The operations of one improve_tet_mesh pass (improve_tet_mesh.h, steps 1–4), each scheduled from a
// priority queue of the worst tets: the live tets below the operation's threshold that changed since the
// operation last examined them (TetConnectivity's change stamps, one Examined per operation), worst
// first; the new tets an operation makes that are still below the threshold are queued again. Counts of
// attempts and successes go to the pass report. Each checks `meter` for cancellation between local
// operations (every kCancelStride of them), so a cancel leaves no operation half-applied.
// Private to engine/quality (improve_passes.cpp).
#pragma once
#include <hewmesh/core/progress_meter.h>
#include <hewmesh/core/tet_connectivity.h>
#include <hewmesh/quality/improve_tet_mesh.h>

#include <cstdint>
#include <vector>

namespace hewmesh::quality::detail {

inline constexpr int kCancelStride = 64;

// Per tet slot, the mesh clock when the slot was last examined by a schedule (grown as slots are added): a
// tet is worth examining again only if a stamp of its vertices is newer (something around it changed).
struct Examined {
  std::vector<uint64_t> at;
  bool fresh(const core::TetConnectivity& mesh, int32_t t);
  void mark(const core::TetConnectivity& mesh, int32_t t);
};

// Step 1: for each bad tet (below flip_below) the best improving 2-3 swap of its faces or removal of its
// edges (flip_faces.h, remove_edge.h).
void topological_pass(core::TetConnectivity& mesh, const ImproveTetMeshParams& params, Examined& examined,
                      ImprovePassReport& r, core::ProgressMeter& meter);
// Step 3: for each tet still below split_below, a split of one of its edges interior to one material
// (split_edge.h), the halves still bad split again.
void split_pass(core::TetConnectivity& mesh, VertexRoles& roles, const ImproveTetMeshParams& params,
                const SmoothVerticesParams& smooth, Examined& examined, ImprovePassReport& r, core::ProgressMeter& meter);
// Step 4: the bad boundary and interface caps among the tets below flip_below (remove_cap.h).
void cap_pass(core::TetConnectivity& mesh, VertexRoles& roles, const ImproveTetMeshParams& params, double deviation,
              VolumeBudget& budget, Examined& examined, ImprovePassReport& r, core::ProgressMeter& meter);
// Interface edge flips for the tets below flip_below (flip_interface_edge.h): the best flip among a tet's
// edges that passes every gate.
void interface_flip_pass(core::TetConnectivity& mesh, VertexRoles& roles, const ImproveTetMeshParams& params,
                         double deviation, VolumeBudget& budget, Examined& examined, ImprovePassReport& r,
                         core::ProgressMeter& meter);
// Surface vertex offsets (offset_surface_vertex.h) for the tets below offset_below: each of their surface
// vertices tries an offset along the interface normal while the tet is still bad.
void offset_pass(core::TetConnectivity& mesh, VertexRoles& roles, const ImproveTetMeshParams& params,
                 const SmoothVerticesParams& smooth, VolumeBudget& budget, Examined& examined, ImprovePassReport& r,
                 core::ProgressMeter& meter);
// Volume restoration (restore_volumes.h) once some material drifted past restore_above of its budget:
// the budget's drift is reset to what is left, and if the budget had been binding (some drift past half
// of it) the bad tets with a surface vertex are re-stamped, so the next smoothing retries the moves it
// refused for want of budget.
void restore_pass(core::TetConnectivity& mesh, VertexRoles& roles, const ImproveTetMeshParams& params, double deviation,
                  VolumeBudget& budget, ImprovePassReport& r, core::ProgressMeter& meter);

}  // namespace hewmesh::quality::detail
