// From the converged partition to the output label volume: clusters renumbered by ascending centroid
// (0 = the darkest; with a mask 1..L and 0 outside, so that 0 always means "outside"), small isolated
// segments merged (the paper's step 4, merge_segments.h), and the report's per-cluster fields.
#pragma once
#include <hewmesh/segment/cvt_input.h>
#include <hewmesh/segment/segment.h>

#include <cstdint>
#include <span>
#include <vector>

namespace hewmesh::segment {

// The partition as output labels without merging (what a live view shows between iterations). labels: n
// class indices; centroids: their L generators (equal centroids keep their class order).
LabelVolume preview_labels(const CvtInput& in, std::span<const uint8_t> labels, std::span<const float> centroids);

// Renumbers `labels` (n class indices, changed in place) by ascending centroid, merges the components
// smaller than p.min_segment_voxels (0: default_min_segment(grid)) when p.merge, and returns the output
// label volume. Fills report.centroids (sorted, in image units lo + c · (hi − lo)), class_voxels (voxels
// per output cluster after merging), min_segment_voxels, merged_segments and merged_voxels.
LabelVolume finish_segmentation(const CvtInput& in, std::vector<uint8_t>& labels, std::span<const float> centroids,
                                const SegmentParams& p, SegmentReport& report);

}  // namespace hewmesh::segment
