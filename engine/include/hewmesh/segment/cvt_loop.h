// The iteration of the CVT segmentation (segment.h), written once for every device: start_segmentation
// prepares the problem, a driver sets up its per-voxel steps (CvtSteps, cvt_steps.h) on it, and
// run_segmentation iterates and finishes. segment_volume is
//     CvtStart s = start_segmentation(image, mask, p);
//     return run_segmentation(s, p, cpu_cvt_steps(s.input, p, s.edge_table, s.threads));
//
// Iteration t = 1 .. p.max_iterations, from U_0 = the intensity-only assignment to C_0:
//   1. while t ≤ p.bias_iterations (bias on): fit the bias field to U_t and C_t (fit_bias_field, starting
//      from the previous fit) and correct the intensities, g = f / b (correct_bias);
//   2. E_t = E(C_t; U_t) and C_{t+1} from the update sums (cvt_update.h);
//   3. stop if the energy converged (cvt_convergence.h); otherwise, unless t = max_iterations, U_{t+1} =
//      the Jacobi sweep with C_{t+1} and the counts of U_t;
//   4. progress(t) with E_t, the relative change, the changed voxels and a snapshot of the partition.
// Then, with p.pv_volumes, the class boundaries are moved to the partial-volume volumes (pv_volumes.h,
// volume_assignment.h; on the host, with CPU ring counts, whatever the device), and the partition is
// finished (finish_segmentation.h) with the last generators.
#pragma once
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/segment/cvt_input.h>
#include <hewmesh/segment/cvt_steps.h>
#include <hewmesh/segment/segment.h>

#include <vector>

namespace hewmesh::segment {

// The problem before the first iteration.
struct CvtStart {
  CvtInput input;                 // validated, scaled input (prepare_cvt_input)
  std::vector<float> centroids;   // C_0: L generators in [0, 1] units (initial_centroids)
  double lambda = 0;              // the resolved λ ≥ 0 (resolve_lambda; 0 is reported for k-means)
  std::vector<float> edge_table;  // edge_weight_table(λ, ring size of p.omega): ring size + 1 values
  int threads = 1;                // p.threads resolved (0: all hardware threads), ≥ 1
  SegmentReport report;           // the header filled: method, classes, λ, σ̂, ω, seed, init, bias,
                                  // interior_centroids, clustered_voxels, intensity_lo/hi
  core::Stopwatch clock;          // started before validation; the report's `seconds`
};

// Validates p and the input, scales it and picks C_0 and λ. Throws Error(InvalidInput) as segment_volume.
CvtStart start_segmentation(const Volume& image, const LabelVolume* mask, const SegmentParams& p);

// Runs the iteration on `steps` (set up on `start`, which must be the one start_segmentation made for the
// same p) and returns the finished labels and the full report. `start` is used up: its report is moved
// into the result and its intensities (input.f) are freed before the partition is finished. Throws what
// the steps throw.
SegmentResult run_segmentation(CvtStart& start, const SegmentParams& p, const CvtSteps& steps);

}  // namespace hewmesh::segment
