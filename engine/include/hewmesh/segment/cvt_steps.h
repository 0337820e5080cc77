// The per-iteration work of the CVT segmentation, as the seam between the one iteration loop
// (run_segmentation, cvt_loop.h) and the device that does the per-voxel work. The loop owns everything
// else: initialisation, the bias-field refits, the energy and convergence tests, progress, merging and the
// report. The CPU reference fills the steps with the engine's functions (cpu_cvt_steps); the Vulkan
// driver (host/…/segment_gpu.h) fills them with device dispatches.
//
// The loop calls, in this order:
//   assign_initial(C_0)                       once, before the first iteration;
//   per iteration t = 1, 2, …:
//     labels(), set_intensities(g)            while the bias field is refitted (t ≤ bias_iterations);
//     sums(C_t)                               E(C_t; U_t) and the update sums;
//     reassign(C_{t+1})                       unless iteration t is the last;
//     labels()                                only when a progress callback asks for a snapshot;
//   labels()                                  once after the last iteration;
//   reassign(C, β), labels()                  per round of the volume-unbiased assignment (p.pv_volumes,
//                                             volume_assignment.h), if any;
//   labels()                                  once at the end (the partition to finish);
//   release()                                 once, right after that copy is made (if set);
//   report(r)                                 once, last (if set).
// Labels are class indices 0..L−1 (0 outside the clustered region); centroids are L values in the [0, 1]
// units of CvtInput::f.
#pragma once
#include <hewmesh/segment/cvt_input.h>
#include <hewmesh/segment/cvt_update.h>
#include <hewmesh/segment/segment.h>

#include <cstdint>
#include <functional>
#include <span>

namespace hewmesh::segment {

struct CvtSteps {
  // U_0: every clustered voxel to its nearest generator by intensity alone (no edge term), then, for the
  // edge-weighted methods, the ω-ring counts of U_0.
  std::function<void(std::span<const float> centroids)> assign_initial;
  // One Jacobi sweep (cvt_assign): every clustered voxel to argmin_k dist²(g_i, c_k) + offsets[k] with the
  // counts of the current partition (k-means: intensity only), then the counts brought up to date. offsets:
  // empty during the iteration (none), L values in the volume-unbiased assignment. Returns the number of
  // voxels whose label changed.
  std::function<int64_t(std::span<const float> centroids, std::span<const float> offsets)> reassign;
  // E(C; U) and the update sums of the current partition with these generators (cvt_update).
  std::function<CvtSums(std::span<const float> centroids)> sums;
  // The bias-corrected intensities g (n values) replace the current ones (initially CvtInput::f). The span
  // stays valid and unchanged until the next call or the end of the run, so a driver may keep it.
  std::function<void(IntensityView g)> set_intensities;
  // The current partition, n class indices; valid until the next call of any step.
  std::function<std::span<const uint8_t>()> labels;
  // Optional: the partition to finish has been copied and no step but report() follows, so the driver may
  // free its per-voxel state (the CPU steps free their ring counts and both label arrays) before
  // the loop merges small segments, the run's largest transient allocation.
  std::function<void()> release;
  // Optional: the driver's fields of the report (device, kernel_seconds, seconds_counts).
  std::function<void(SegmentReport& report)> report;
};

// The CPU reference steps: cvt_assign, RingCounts (built for EWCVT and HEWCVT, updated incrementally from
// the changed voxels) and cvt_update with interior_centroids(p), on `threads` threads (≥ 1). in and
// edge_table (edge_weight_table for ω's ring size) must outlive the steps; the report step fills
// seconds_counts (the ring-count building and updates) and device = "cpu-reference".
CvtSteps cpu_cvt_steps(const CvtInput& in, const SegmentParams& p, std::span<const float> edge_table, int threads);

}  // namespace hewmesh::segment
