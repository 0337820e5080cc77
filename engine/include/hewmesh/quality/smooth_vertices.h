// smooth_vertices: optimisation-based smoothing (the paper's section 4, after Leng et al. 2013). Vertex v
// is moved to decrease ε(x) = Σ_{η ∋ v} max(1/Q_η(x) − q, 0)^p over the tets η around it, Q the Joe–Liu
// quality (so only tets worse than 1/q count, and larger p weighs the worst more), by steepest descent on
// the analytic gradient with a backtracking line search. Each trial position is first constrained by the
// vertex's role (vertex_roles.h): interior vertices move freely, surface vertices are projected back onto
// their original interface/boundary star, curve vertices onto their original feature segments, corners
// stay. Then, while v's worst tet is still below smooth_below, a non-smooth max-min ascent (Freitag &
// Ollivier-Gooch 1997): the direction is the least-norm point of the convex hull of the active tets'
// quality gradients (projected on the surface's tangent plane or the curve's chord), the step the one
// where an inactive tet's linear model would become the worst, halved until the true worst improves.
// A move is kept only if the worst quality around v rises by min_gain (or ε drops by min_energy_drop and the
// worst does not fall),
// every tet around v stays positive, v's interface star stays within max_surface_deviation (mm, both directions) of the
// original surface and, with a VolumeBudget, no material's accumulated volume change leaves its budget;
// otherwise v is not moved (Failed). Moving an interior vertex keeps every material volume exactly (all
// its tets are of one material). Connectivity is never changed.
#pragma once
#include <hewmesh/core/tet_connectivity.h>
#include <hewmesh/progress.h>
#include <hewmesh/quality/vertex_roles.h>

#include <cstdint>
#include <utility>
#include <vector>

namespace hewmesh::quality {

struct SmoothVerticesParams {
  double q = 2.5;                     // ε's offset: tets with 1/Q <= q (Q >= 1/q = 0.4) do not count
  double p = 4.0;                     // ε's exponent
  int max_iterations = 6;             // descent steps per vertex
  int max_halvings = 12;              // line-search halvings per step
  double initial_step = 0.3;          // largest first step, as a fraction of the mean edge length around v
  double max_surface_deviation = 0.2; // mm
  double smooth_below = 0.4;          // a pass smooths the vertices of tets with Joe–Liu below this
  int max_min_iterations = 8;         // then max-min ascent steps on the worst tets (0: ε descent only)
  double active_band = 0.02;
  // A move is kept if the worst quality around v rises by more than min_gain, or it does not fall and ε
  // drops by more than min_energy_drop (relative): no endless micro-moves that only keep the schedule busy.
  double min_gain = 1e-4;
  double min_energy_drop = 0.01;          // tets within this of the worst quality are active in the max-min step
  // The max-min phase's quality: min(Joe–Liu, dihedral_weight · biased sine of the dihedral angles), obtuse
  // angles' sines scaled by obtuse_bias (see smooth_vertices.cpp); dihedral_weight 0: Joe–Liu alone.
  double dihedral_weight = 0.3 / 0.3420201433256687;  // Joe–Liu 0.3 <-> 20° (and 150°)
  double obtuse_bias = 0.3420201433256687 / 0.5;      // sin 20° / sin 30°
  // rounds: a pass smooths in rounds of independent vertices (no two share a tet; greedy colouring, worst
  // first), each round's moves proposed on one snapshot and committed worst first, the proposals on TBB
  // threads with `parallel` (the result is the same with any number of threads). Off by default: the
  // four vertices of a bad tet land in four different rounds instead of being moved one after another,
  // which repairs less per pass than one vertex at a time.
  bool rounds = false;
  bool parallel = true;
};

// Per-material volume drift allowed to surface moves: |Σ ΔV_m| <= fraction × V_m (moves that bring the
// drift back towards 0 are always allowed).
struct VolumeBudget {
  double fraction = 0.002;
  std::vector<double> reference, change;  // indexed by material
};
VolumeBudget make_volume_budget(const core::TetConnectivity& mesh, double fraction);
// Per material around v, the volume change (material, ΔV) of moving v to x.
std::vector<std::pair<uint16_t, double>> volume_changes(const core::TetConnectivity& mesh, int32_t v, const Eigen::Vector3d& x);
// Would the changes dv keep every material within the budget (or bring its drift back towards 0)?
bool within_budget(const VolumeBudget& budget, const std::vector<std::pair<uint16_t, double>>& dv);

// ε at position x for vertex v (+∞ if a tet around v would be inverted or flat); optionally its gradient.
double smoothing_energy(const core::TetConnectivity& mesh, int32_t v, const Eigen::Vector3d& x, double q, double p,
                        Eigen::Vector3d* gradient = nullptr, double* min_quality = nullptr);

// The quality the max-min phase raises and every move is gated on: min(Joe–Liu, dihedral_weight · the least
// over the six dihedral angles of sin θ, times obtuse_bias where θ > 90°); Joe–Liu alone when
// dihedral_weight is 0. Points as in tet_quality.h (positive orientation).
double smoothing_quality(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                         const Eigen::Vector3d& d, const SmoothVerticesParams& params);

// smoothing_quality of the positive tet (x, b, c, d) and its gradient in x: Joe–Liu's where Joe–Liu is the
// smaller term, else that of dihedral_weight × the least biased dihedral sine (what the max-min phase
// ascends; zero where that sine is ~0 or the tet is not positive).
double smoothing_quality_gradient(const Eigen::Vector3d& x, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                  const Eigen::Vector3d& d, const SmoothVerticesParams& params,
                                  Eigen::Vector3d& gradient);

// Move vertex v (Applied), or leave it (NotApplicable: a corner, or nothing to gain; Failed: no
// admissible improving position).
core::OpOutcome smooth_vertex(core::TetConnectivity& mesh, const VertexRoles& roles, int32_t v, const SmoothVerticesParams& params,
                        VolumeBudget* budget = nullptr);

// smooth_vertex for an interior vertex that is not in the mesh yet (an edge split's trial, which is then
// kept or dropped without touching the mesh): v has the next vertex index and the Interior role in roles,
// sits at x, and its tets would be `tets` (each holding v, the others' positions from mesh.vertices), in
// the order tets_of(v) would list them. The same arithmetic as smooth_vertex on the mesh with those tets,
// so the same move; Applied: x is the new position.
core::OpOutcome smooth_new_vertex(const core::TetConnectivity& mesh, const VertexRoles& roles, int32_t v,
                            const std::vector<std::array<int32_t, 4>>& tets, Eigen::Vector3d& x,
                            const SmoothVerticesParams& params);

struct SmoothPassCounts {
  int64_t attempts = 0, successes = 0;
};

// One pass over the vertices of tets with Joe–Liu below params.smooth_below, worst first. With `tried`
// (per vertex, the mesh clock when it was last attempted; grown as needed), only the vertices whose
// neighbourhood changed since their last attempt (TetConnectivity stamps) are attempted. progress: only
// its cancellation is used, checked between vertex moves (Error(Cancelled); every move made is whole).
SmoothPassCounts smooth_vertices(core::TetConnectivity& mesh, const VertexRoles& roles, const SmoothVerticesParams& params,
                                 VolumeBudget* budget = nullptr, std::vector<uint64_t>* tried = nullptr,
                                 const Progress& progress = {});

}  // namespace hewmesh::quality
