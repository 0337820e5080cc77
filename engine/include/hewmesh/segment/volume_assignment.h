// The volume-unbiased assignment: after the iteration, shift the boundary between each two classes
// adjacent in intensity so that every class's voxel count matches its expected volume under partial volume
// (pv_volumes.h), keeping the generators and the edge term.
//
// The assignment of eq. (1) puts a voxel between classes a and b (c_a < c_b) at the midpoint of the two
// generators. With pure-tissue generators (interior centroids) that loses thin structures: a one-voxel
// sulcus blurred by the point-spread function holds less than half CSF in every voxel, and the edge term
// adds a pull towards the surrounding class. A per-class term β_k added to dist² moves the intensity
// threshold between a and b by (β_b − β_a) / (2 (c_b − c_a)). Each round sets, for every boundary between
// adjacent tissue classes, the threshold shift u that closes the gap between the cumulative target and the
// cumulative count of the classes below it (Newton steps with the histogram density at the threshold,
// |u| ≤ max_shift · (c_b − c_a)), then has the driver do one Jacobi sweep (cvt_assign with the β and the
// ring counts of the current labels; CvtSteps::reassign). It stops once every cumulative count is within
// `tolerance` of the chain's voxels ("tolerance"); or once every boundary still outside it has its shift at
// the ±max_shift bound, pushing outwards, and the last sweep moved its count by less than stall · tolerance
// of the chain ("bound": the offsets no longer change, and sweeps at fixed offsets only let the edge term
// settle, a few hundred voxels a sweep); or after `rounds` rounds ("rounds"). A masked background
// (PvVolumes::background) keeps its boundary.
#pragma once
#include <hewmesh/segment/cvt_input.h>
#include <hewmesh/segment/pv_volumes.h>

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace hewmesh::segment {

struct VolumeAssignmentParams {
  int rounds = 12;           // ≥ 0
  double tolerance = 2e-3;   // of the chain voxels, > 0
  double max_shift = 0.25;   // largest threshold shift, as a fraction of the gap between the two generators
  double stall = 0.25;       // ≥ 0: the "bound" stop's movement per sweep, as a fraction of tolerance
};

struct VolumeAssignment {
  std::vector<float> offsets;  // the final β_k (L values, [0,1]² units)
  int rounds = 0;              // rounds done (sweeps)
  int64_t changed = 0;         // voxels whose label the rounds changed (net of flips back)
  double max_gap = 0;          // after the last round: largest |target − count| over the cumulative
                               // boundaries, as a fraction of the chain voxels
  const char* stop = "none";   // why the rounds ended: "tolerance", "bound", "rounds" ("none": nothing to do)
};

// One sweep with these L per-class offsets; returns the new labels (n class indices, valid until the next
// call).
using VolumeSweep = std::function<std::span<const uint8_t>(std::span<const float> offsets)>;

// g: n intensities the sweeps assign; centroids: L generators; targets: estimate_pv_volumes's result for
// `labels` (n class indices, the partition before the first sweep, valid until the first sweep).
VolumeAssignment assign_to_volumes(const CvtInput& in, IntensityView g, std::span<const float> centroids,
                                   const PvVolumes& targets, std::span<const uint8_t> labels, const VolumeSweep& sweep,
                                   const VolumeAssignmentParams& p = {});

}  // namespace hewmesh::segment
