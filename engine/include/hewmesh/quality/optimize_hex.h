// optimize_hex: optimisation-based smoothing of a hex mesh that maximises the minimum scaled Jacobian
// (the paper's section 4 after pillowing; Zhang et al. 2010), one vertex at a time.
//
// Vertices are classified from the faces of their own hexes, only those of hexes below target (so the
// work stays near the bad hexes): interior (no material boundary face) vertices move freely;
// a vertex on exactly one material interface or boundary surface moves only in that surface's tangent
// plane at its starting position and at most max_surface_move × its shortest edge from there (it stays
// on its surface to first order); vertices where several surfaces meet (feature curves and corners) and
// vertices on a crease of their surface (a boundary quad turned more than feature_angle) stay.
// The quality of a corner is q = min(SJ, 3/κ) (scaled Jacobian, condition number; q ≥ 0.3 means SJ ≥ 0.3
// and κ ≤ 10; q ≤ 0 for an inverted corner), and a vertex's quality is the worst q of the corners it
// takes part in (in each of its hexes its own and its three edge neighbours'). Each pass takes the
// movable vertices of hexes below `target`, worst first, and hill-climbs each vertex's quality for up to
// max_rounds rounds: steps along the (forward-difference) gradient of its worst corner, along the sum of
// the unit gradients of its nearly-worst corners and towards the centroid of its hexes, keeping the best
// strict improvement and shrinking the step when none improves. A move is applied only when the vertex's
// quality strictly improves, so the mesh's worst corner quality never decreases, a positive mesh never
// gets a non-positive corner, and an inverted hex is untangled when a move can raise it. Later passes
// take only the hexes still below target that the previous pass touched, so the work stays near the bad
// hexes. Input: a hex mesh with in-range indices.
//
// Both optimize_hex and move_towards visit their vertices in batches that run in parallel (TBB): a
// vertex goes one batch after the last earlier vertex it shares a hex with, and tries of vertices that
// share no hex commute, so the result is exactly the serial loop's (`parallel = false` runs that loop;
// a test compares them). A vertex whose try failed is skipped until a corner of its hexes moves.
#pragma once
#include <hewmesh/hex_mesh.h>
#include <hewmesh/progress.h>

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace hewmesh::quality {

struct OptimizeHexParams {
  double target = 0.4;            // optimise vertices of hexes whose corner quality is below this
  int max_passes = 12;
  int max_rounds = 4;             // hill-climbing rounds per vertex and pass
  double step = 0.3;              // first trial step, relative to the vertex's shortest incident edge
  bool move_surface = true;       // let single-surface vertices slide in their tangent plane
  double max_surface_move = 0.3;  // relative to the shortest incident edge
  double feature_angle = 35;      // degrees; a surface vertex with a quad turned further from its normal stays
  bool parallel = true;           // conflict-free parallel batches (false: the serial loop, same result)
};

struct OptimizeHexReport {
  double scaled_jacobian_min_before = 0, scaled_jacobian_min_after = 0;
  int64_t below_target_before = 0, below_target_after = 0;  // hexes whose worst corner quality is below target
  int64_t free_vertices = 0, surface_vertices = 0, fixed_vertices = 0;  // of the vertices of bad hexes
  int64_t attempts = 0, moves = 0, passes = 0;
  int64_t skipped = 0;  // tries skipped: the vertex failed before and no corner of its hexes moved since
  double seconds = 0;
};

// progress: the passes done of max_passes; cancellation is checked between vertex tries (Error(Cancelled),
// the mesh then partly optimised, every hex as valid as before).
void optimize_hex(HexMesh& mesh, const OptimizeHexParams& params = {}, OptimizeHexReport* report = nullptr,
                  const Progress& progress = {});

// move_towards: moves vertex v (v < targets.size()) towards targets[v] as far as its hexes allow: the
// largest of the fractions 1, 3/4, 1/2, 1/4 of the way at which the worst corner quality min(SJ, 3/κ)
// it takes part in stays at or above min(min_quality, its value before the move); otherwise it stays. Passes
// repeat while some vertex still short of its target moves. Used after pillowing to put interface
// vertices on the dual-contouring mass centres (the paper's smooth boundary) without flattening hexes.
// Moving towards mass centres cuts convex corners, so thin materials lose volume: with max_volume_change > 0, while some material's volume differs from its volume
// before the moves by more than that fraction, the moved vertices whose going back would give most of
// it back go back (all the way, else half way, as far as the same quality floor allows), until it is
// within half of that fraction or no such vertex is left.
struct MoveTowardsParams {
  double min_quality = 0.3;
  int max_passes = 4;
  double max_volume_change = 0.01;  // per material, relative; 0: no volume guard
  bool parallel = true;             // conflict-free parallel batches (false: the serial loop, same result)
};

struct MoveTowardsReport {
  int64_t targets = 0;          // vertices whose target differs from their position
  int64_t reached = 0;          // moved all the way
  int64_t partly = 0;           // moved part of the way
  int64_t returned = 0;         // sent back towards their start by the volume guard
  double seconds = 0;
};

// progress: cancellation checked between vertex tries (Error(Cancelled)), the fraction at the end.
void move_towards(HexMesh& mesh, const std::vector<Eigen::Vector3d>& targets, const MoveTowardsParams& params = {},
                  MoveTowardsReport* report = nullptr, const Progress& progress = {});
// move_towards in `rounds` rounds, round k to start + k/rounds × (target − start), so that neighbours
// (a boundary vertex and its pillow copies, the two sides of a thin layer) advance together instead of
// the first one taking all the room; every round's volume guard is against the volumes before the first
// (so the rounds together stay within max_volume_change; a round gives back only its own moves).
// The report sums the rounds' returned counts and seconds; targets/reached/partly are the last round's
// (whose targets are the full ones). rounds ≤ 1 is move_towards. progress: the rounds done, and
// cancellation as move_towards.
void move_towards_in_rounds(HexMesh& mesh, const std::vector<Eigen::Vector3d>& targets, int rounds,
                            const MoveTowardsParams& params = {}, MoveTowardsReport* report = nullptr,
                            const Progress& progress = {});

}  // namespace hewmesh::quality
