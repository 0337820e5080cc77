// The stopping tests of the CVT iteration (the paper's step 3 and two guards beyond it). E_t is the
// energy recorded at iteration t (cvt_update.h); the loop (cvt_loop.h) stops at iteration t when
//     (energy_converged(E_{t−1}, E_t) or energy_cycle_converged(E_1..E_t)) and not bias_still_moving,
// or after SegmentParams::max_iterations.
#pragma once
#include <hewmesh/segment/segment.h>

#include <cstdint>
#include <span>

namespace hewmesh::segment {

// The paper's test |E_t − E_{t−1}| / E_{t−1} < tolerance. previous: E_{t−1}, NaN at the first iteration
// (never converged then); relative_change (may be null): that ratio, 0 at the first iteration. E_{t−1} ≤ 0
// gives ratio 0 (converged for any tolerance > 0).
bool energy_converged(double previous, double current, double tolerance, double* relative_change);

// A 2-cycle of the Jacobi sweep: every voxel is reassigned from the same counts, so the same few voxels
// (ties between a voxel's intensity and its neighbours' votes) can flip back and forth while E_t
// alternates between two values that never meet the paper's test. True when |E_t − E_{t−2}| / E_{t−2} <
// tolerance; `history` = E_1..E_t (false with fewer than three energies or E_{t−2} ≤ 0).
bool energy_cycle_converged(std::span<const double> history, double tolerance);

// While the bias field is still refitted (p.bias and iteration ≤ p.bias_iterations), the energy can stall
// by chance while the field still moves the labels: true when the last reassignment (the last entry of
// changed_history, the changed voxels per iteration so far) changed more than 0.1% of the `clustered`
// voxels. False with the bias off, after the refits, or with an empty history.
bool bias_still_moving(const SegmentParams& p, int iteration, std::span<const int64_t> changed_history,
                       int64_t clustered);

}  // namespace hewmesh::segment
