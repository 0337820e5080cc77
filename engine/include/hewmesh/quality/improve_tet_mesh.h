// improve_tet_mesh: tetrahedral quality improvement with material interfaces kept (the paper's section 4,
// Leng et al. 2013; in the spirit of Klingner & Shewchuk's Stellar). Each pass
//   1. takes the tets with Joe–Liu below flip_below from a priority queue, worst first, and applies the best
//      improving topological operation among the 2-3 swaps of its faces (flip_faces.h) and the removals of
//      its edges (remove_edge.h: 3-2, 4-4 and larger rings), pushing the new tets that are still bad;
//   2. smooths the vertices of the tets below smooth.smooth_below, worst first (smooth_vertices.h);
//   3. for the tets still below split_below after both (nothing else worked), worst first, splits one of
//      their edges interior to one material with the new vertex smoothed (split_edge.h);
//   4. removes the bad boundary caps left (tets with two faces on the outer boundary, remove_cap.h), whose
//      bad angle sits at a boundary edge no other operation reaches, and (with cap.interfaces) gives interface
//      caps (two faces against one other material) to that material, within the volume and deviation gates (so caps
//      change the surface: the exposed faces are held to the deviation gate instead of being kept);
// each step after the first pass looking only at the tets and vertices around which something changed
// since it last looked at them (TetConnectivity's change stamps), so the work follows the bad tets;
// and passes repeat until nothing changes, the worst Joe–Liu and the dihedral extremes stop improving, the target minimum
// dihedral angle is reached or max_passes have run. Every operation is rejected if it would invert a tet,
// lower the worst Joe–Liu among the tets it touches, or change an interface: topological operations only
// touch faces and edges inside one material, and vertex moves stay on the original interface (vertex_roles.h)
// within max_surface_deviation and a per-material volume budget. Vertex indices are kept (edge splits append
// vertices); tets are renumbered.
//
// A mesh of at least 2 × min_part_tets tets is improved in parts (tet_submesh.h) so that several cores share
// the work: phase 1 cuts it into `parts` slabs and runs all of the above on each slab at once, the
// vertices on the cuts locked; phase 2 runs it again on the tets within band_rings vertex rings of each
// cut, whose vertices are then free, with the band's own boundary locked. Each part has its own volume
// budget and restoration, so the whole mesh's volumes are kept as well; the deviation gates measure
// against the whole input's surfaces. The result depends on `parts`, not on the number of threads.
//
// After the passes (whole mesh or parts), cleanup rounds improve the regions round the tets still short of
// the cleanup targets again from a fresh schedule, and a rescue round with a wider interface gate follows
// while tets are short of the rescue bounds (see the parameters).
//
// Last, the surface moves that made two surface faces cross (two sheets of the outer boundary pushed
// through each other across a thin gap of background by the smoothing, the offsets or the restorations)
// are undone locally, back towards the input's positions (repair_surface_crossings.h), so the output's
// surfaces are embedded where the input's were.
//
// Input: a mesh passing check_tet_mesh (positive tets; Error(InvalidInput) otherwise). Output: the
// improved mesh; report (optional) holds before/after quality, per-pass counts per operation, the
// interface deviation and the time. progress (optional): the fraction done (passes, phases, cleanup
// rounds) with the last pass's worst quality; a cancel request is honoured between local operations, on
// every thread of the parts, and the call then throws Error(Cancelled) (no output; report partly filled).
#pragma once
#include <hewmesh/quality/flip_faces.h>
#include <hewmesh/quality/flip_interface_edge.h>
#include <hewmesh/quality/offset_surface_vertex.h>
#include <hewmesh/quality/remove_cap.h>
#include <hewmesh/quality/remove_edge.h>
#include <hewmesh/quality/repair_surface_crossings.h>
#include <hewmesh/quality/restore_volumes.h>
#include <hewmesh/quality/smooth_vertices.h>
#include <hewmesh/quality/split_edge.h>
#include <hewmesh/quality/surface_deviation.h>
#include <hewmesh/core/tet_quality.h>
#include <hewmesh/progress.h>
#include <hewmesh/tet_mesh.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace hewmesh::quality {

struct ImproveTetMeshParams {
  int max_passes = 8;
  double target_min_dihedral = 0;   // degrees; > 0: stop once the mesh's minimum dihedral reaches it
  double flip_below = 0.4;          // tets with quality below this are queued for topological operations
  // The quality that schedules the operations (TetConnectivity::quality): Joe–Liu, or the combined quality
  // min(Joe–Liu, smooth.dihedral_weight · biased dihedral sine) (at the defaults Joe–Liu 0.3, 20° and 150°
  // all give 0.3), which also sees the tets with a bad dihedral angle but a fair Joe–Liu.
  // 0: Joe–Liu everywhere; 1: the combined quality selects the vertices to smooth (the smoothing's own
  // gate is the combined quality anyway); 2: it also schedules and gates the topological operations.
  int dihedral_schedule = 1;
  // The combined quality used for scheduling puts smooth_below at this dihedral angle (degrees; its weight
  // is smooth.smooth_below / sin(angle)); <= 0: smooth.dihedral_weight (27° at the defaults).
  double dihedral_schedule_angle = 0;
  bool smoothing = true, face_swaps = true, edge_removal = true, edge_split = true;
  bool cap_removal = true;          // boundary cap removal and interface cap relabelling (remove_cap.h)
  double split_below = 0.35;        // tets still below this Joe–Liu after swaps try splitting their edges
  int split_edges_per_tet = 6;      // the longest this many edges interior to one material (each trial costs)
  SmoothVerticesParams smooth{};
  double max_surface_deviation = -1;  // mm; < 0: surface_deviation_fraction × the input's mean edge length
  double surface_deviation_fraction = 0.3;
  // Per material, relative: the volume drift surface moves and cap removals may accumulate between two
  // restorations.
  double max_volume_change = 0.005;
  // Pass p may spend only min(1, p / volume_ramp_passes) of max_volume_change (0: all from the first pass):
  // the first passes move surface vertices of tets that only need to become fair, and would otherwise spend
  // the budget that the worst tets need later.
  double volume_ramp_passes = 0;
  // Volume restoration (restore_volumes.h) at the end of every pass: each material's volume is given back
  // by tiny normal offsets of its surface vertices and the budget's drift is reset to what is left, so
  // the budget bounds the drift of one pass instead of the whole run, and the output's volumes end within
  // restore.tolerance of the input's. The vertices of the tets below smooth.smooth_below that touch a
  // surface are then re-stamped, so the next smoothing retries the moves the budget refused.
  bool restore_volumes = true;
  // A pass restores only once some material's drift exceeds restore_above × max_volume_change (each
  // restoration sweeps every surface vertex); the run always ends with one restoration, so the output's
  // volumes are within restore.tolerance anyway.
  double restore_above = 0.2;
  RestoreVolumesParams restore{};     // max_surface_deviation is set to the smoothing's gate
  // Surface vertex offsets (offset_surface_vertex.h) for the tets whose combined quality (smoothing_quality)
  // is still below offset_below after the other operations, worst first, before the restoration: their
  // surface vertices move along the interface normal within the deviation gate, which lifts the flat tets
  // on nearly flat interface edges that no slide along the interface can repair.
  bool surface_offsets = true;
  double offset_below = 0.35;
  OffsetSurfaceVertexParams offset{};  // max_surface_deviation and quality are set to the smoothing's
  FlipFacesParams flip{};
  RemoveEdgeParams edge{};
  SplitEdgeParams split{};
  RemoveCapParams cap{};            // which boundary caps count as bad (the targets: Joe–Liu 0.3, 20°, 150°)
  // Interface edge flips (flip_interface_edge.h) for the tets below flip_below, after the cap pass: for
  // bad angles at a nearly flat interface edge, which no operation inside one material reaches. Each flip
  // spends volume budget (a tet changes sides) that the surface moves of the worst tets may need later.
  bool interface_flips = false;
  FlipInterfaceEdgeParams interface_flip{};
  // Parts (tet_submesh.h), so that several cores share the work: a mesh of at least 2 × min_part_tets
  // tets is cut into `parts` slabs across its longest axis (balanced by tets, a tet below flip_below
  // weighing 1 + bad_tet_weight); the slabs are improved at once, each as above with the vertices on its
  // cut locked; then the tets within band_rings vertex rings of each cut (the cut's vertices free, the
  // band's own boundary locked) are improved the same way, the bands at once. Volumes are restored per
  // part, so the whole mesh's are too. The result depends on `parts`, not on `threads` (0: the
  // hardware's). parts 1: the whole mesh at once, on one thread.
  int parts = 2;
  int threads = 0;
  // Phase 1's passes at most (0: max_passes); the bands and the cleanup use max_passes. The slabs' late
  // passes are the long tail of the work, which the cleanup's fresh schedule on the few places left does
  // for less.
  int part_passes = 4;
  int64_t min_part_tets = 250000;
  int band_rings = 3;
  int band_pieces = 2;              // each band is improved as this many pieces at once (its own cuts locked;
                                    // what they leave short of the targets is the cleanup's)
  double bad_tet_weight = 8;
  // Cleanup (phase 3, also after a whole-mesh run): the tets within band_rings vertex rings of the tets
  // still short of these targets are improved again from a fresh schedule, with their region's boundary
  // locked, up to cleanup_rounds times (0: none). The late passes only revisit what changed, so a
  // fresh look at the worst few places still finds repairs.
  // The targets sit a margin above the rescue bounds (Joe–Liu 0.3, 20°, 150°), so that what the cleanup
  // leaves clears them by about that margin.
  int cleanup_rounds = 3;
  double cleanup_joe_liu = 0.31, cleanup_min_dihedral = 21, cleanup_max_dihedral = 148;
  // Rescue (after the cleanup rounds, only when tets are still short of these bounds): one more cleanup
  // round round the tets short of the cleanup targets with the smoothing's interface deviation gate
  // widened by rescue_deviation_scale (<= 1: off), for the tets held by that gate (surface vertices
  // already as far off the input's interface as it allows). The interface deviation may then reach
  // rescue_deviation_scale × the gate.
  double rescue_deviation_scale = 1.3;
  double rescue_joe_liu = 0.3, rescue_min_dihedral = 20, rescue_max_dihedral = 150;
  double min_pass_gain = 1e-3;      // stop when the worst Joe–Liu gains less than this and
  double min_pass_angle = 0.1;      // neither dihedral extreme improves by this (degrees) in a pass
  double min_pass_bad_drop = 0.1;   // and the tets below flip_below did not fall by this fraction
  // The crossing repair after everything else (repair_surface_crossings.h); off only to see what the
  // operations do without it.
  bool repair_crossings = true;
  RepairSurfaceCrossingsParams crossings{};
#ifdef NDEBUG
  bool check_each_pass = false;     // run check_tet_mesh after every pass (throws Error(Internal) on a violation)
#else
  bool check_each_pass = true;
#endif
  core::TetQualityParams histograms{};
};

struct OpCounts {
  int64_t attempts = 0, successes = 0;
};

struct ImprovePassReport {
  int pass = 0;
  int phase = 0;  // 0: the whole mesh; 1: the parts (summed over them; seconds: the slowest's); 2: the bands;
                  // 3: the cleanup regions
  OpCounts flip_23, flip_32, flip_44, edge_removal_5plus, edge_split, smoothing;  // edge removal split by ring size
  OpCounts cap_removal, cap_relabel;  // boundary caps removed, interface caps moved to the other material
  OpCounts interface_flip;            // interface edge flips (flip_interface_edge.h)
  OpCounts surface_offset;            // surface vertices moved off their interface (offset_surface_vertex.h)
  int64_t not_applicable = 0;   // topological evaluations whose preconditions failed (interface, boundary)
  int64_t tets = 0, bad_tets = 0;  // after the pass; bad: Joe–Liu below flip_below
  double joe_liu_min = 0, dihedral_min = 0, dihedral_max = 0;
  double seconds = 0;
  // Wall seconds of the pass's stages (swaps and edge removal, smoothing, splits, caps, the quality sweep)
  // and the process CPU seconds of the whole pass (all threads).
  double topological_seconds = 0, smoothing_seconds = 0, split_seconds = 0, cap_seconds = 0, measure_seconds = 0;
  double cpu_seconds = 0;
  RestoreVolumesReport restore{};     // the volume restoration after the pass (restore_volumes)
  int64_t restamped_tets = 0;         // bad tets at a surface re-stamped after it
};

struct ImproveTetMeshReport {
  core::TetQualityReport before, after;
  std::vector<ImprovePassReport> passes;
  OpCounts flip_23, flip_32, flip_44, edge_removal_5plus, edge_split, smoothing;  // totals
  OpCounts cap_removal, cap_relabel;  // boundary caps removed, interface caps moved to the other material
  OpCounts interface_flip;            // interface edge flips (flip_interface_edge.h)
  OpCounts surface_offset;            // surface vertices moved off their interface (offset_surface_vertex.h)
  RestoreVolumesReport final_restore{};  // the restoration after the last pass
  RepairSurfaceCrossingsReport crossings{};  // the crossing repair (found: what the operations made; left: 0 unless blocked)
  int64_t interior_vertices = 0, surface_vertices = 0, curve_vertices = 0, corner_vertices = 0;
  SurfaceDeviation interface_before{};  // always 0: the input against itself (kept for the report's symmetry)
  SurfaceDeviation interface_after{};   // output interfaces against the input's, mm
  double max_surface_deviation = 0;     // the gate used, mm
  double max_relative_volume_change = 0;  // over materials, |V_after − V_before| / V_before
  std::string stop_reason;
  int parts = 1;                        // 1: the whole mesh at once; else the parts and bands above
  int64_t locked_vertices = 0;          // on the parts' cuts (phase 1)
  int64_t band_tets = 0;                // tets improved again in the bands (phase 2)
  double parts_seconds = 0, band_seconds = 0;  // wall seconds of the two phases
  std::vector<int64_t> cleanup_short_tets;     // per cleanup round: the tets short of the targets before it
  int64_t cleanup_tets = 0;                    // tets in the cleanup regions (summed over rounds)
  double cleanup_seconds = 0;
  int64_t rescue_short_tets = 0;  // tets short of the rescue bounds after the cleanup rounds (0: no rescue)
  int64_t rescue_left_tets = 0;   // ... and after the rescue round (before the crossing repair)
  // The cleanup after the crossing repair (improve_cleanup.h's cleanup_after_repair): the vertices the
  // repair moved, the tets short of the rescue bounds after the repair and at the end, whether that
  // cleanup's result was kept (only when better), its wall seconds.
  int64_t repair_moved_vertices = 0;
  int64_t repair_short_tets = 0, repair_left_tets = 0;
  bool repair_cleanup_kept = false;
  double repair_cleanup_seconds = 0;
  double seconds = 0;
};

TetMesh improve_tet_mesh(const TetMesh& mesh, const ImproveTetMeshParams& params = {},
                         ImproveTetMeshReport* report = nullptr, const Progress& progress = {});

}  // namespace hewmesh::quality
