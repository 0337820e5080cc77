// Step (4) of HEWCVT-3D: merge small isolated segments. A segment is a 6-connected component of equal
// labels among clustered voxels; every component smaller than `min_voxels` that is not the largest
// component of its label is relabelled to the label it shares the most faces with (6-neighbour pairs;
// ties go to the lower label). A component that touches no other label keeps its label. Passes repeat
// (at most max_passes) until nothing merges, so a speck inside a speck ends up in the surrounding class.
// labels: n values (uint8, classes ≤ 255), inside: n flags (1 = clustered); outside voxels are never read
// as neighbours nor changed.
#pragma once
#include <hewmesh/segment/cluster_mask.h>
#include <hewmesh/volume.h>

#include <cstdint>
#include <span>

namespace hewmesh::segment {

struct MergeSegmentsReport {
  int64_t components = 0;       // components found in the first pass
  int64_t merged_segments = 0;  // over all passes
  int64_t merged_voxels = 0;
  int passes = 0;
};

MergeSegmentsReport merge_small_segments(const Grid& grid, std::span<uint8_t> labels, ClusterFlags inside,
                                         int classes, int64_t min_voxels, int max_passes = 4);

}  // namespace hewmesh::segment
