#include <hewmesh/segment/finish_segmentation.h>
#include <hewmesh/segment/merge_segments.h>

#include <algorithm>
#include <numeric>

namespace hewmesh::segment {

namespace {

// rank[k]: the position of cluster k among the clusters sorted by centroid (ties keep their order).
std::vector<uint8_t> centroid_ranks(std::span<const float> centroids, std::vector<int>* order_out = nullptr) {
  const int L = static_cast<int>(centroids.size());
  std::vector<int> order(static_cast<std::size_t>(L));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return centroids[static_cast<std::size_t>(a)] < centroids[static_cast<std::size_t>(b)]; });
  std::vector<uint8_t> rank(static_cast<std::size_t>(L));
  for (int r = 0; r < L; ++r) rank[static_cast<std::size_t>(order[static_cast<std::size_t>(r)])] = static_cast<uint8_t>(r);
  if (order_out) *order_out = std::move(order);
  return rank;
}

}  // namespace

LabelVolume preview_labels(const CvtInput& in, std::span<const uint8_t> labels, std::span<const float> centroids) {
  auto rank = centroid_ranks(centroids);
  LabelVolume out(in.grid, 0);
  const uint16_t offset = in.masked ? 1 : 0;
  for (std::size_t i = 0; i < labels.size() && i < out.data.size(); ++i)
    if (in.inside[i]) out.data[i] = static_cast<uint16_t>(rank[labels[i]] + offset);
  return out;
}

LabelVolume finish_segmentation(const CvtInput& in, std::vector<uint8_t>& labels, std::span<const float> centroids,
                                const SegmentParams& p, SegmentReport& report) {
  const int L = static_cast<int>(centroids.size());
  std::vector<int> order;
  auto rank = centroid_ranks(centroids, &order);
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (in.inside[i]) labels[i] = rank[labels[i]];
  report.centroids.clear();
  for (int r = 0; r < L; ++r)
    report.centroids.push_back(in.lo + double(centroids[static_cast<std::size_t>(order[static_cast<std::size_t>(r)])]) *
                                           (in.hi - in.lo));
  report.min_segment_voxels = p.min_segment_voxels > 0 ? p.min_segment_voxels : default_min_segment(in.grid);
  if (p.merge) {
    MergeSegmentsReport m = merge_small_segments(in.grid, labels, in.inside, L, report.min_segment_voxels);
    report.merged_segments = m.merged_segments;
    report.merged_voxels = m.merged_voxels;
  }
  LabelVolume out(in.grid, 0);
  report.class_voxels.assign(static_cast<std::size_t>(L), 0);
  const uint16_t offset = in.masked ? 1 : 0;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (!in.inside[i]) continue;
    out.data[i] = static_cast<uint16_t>(labels[i] + offset);
    ++report.class_voxels[labels[i]];
  }
  return out;
}

}  // namespace hewmesh::segment
