// What `hewmesh info` reports about a volume's voxels: range, mean and spread, percentiles, a coarse
// histogram, and for integer-valued images the distinct values with their counts. One pass for the range,
// one for the counts; no copy of the volume (percentiles come from exact counts for integer images with a
// range up to 2^20, else from a 4096-bin histogram, to within one bin).
#pragma once
#include <hewmesh/volume.h>

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

namespace hewmesh::io {

struct VolumeSummaryParams {
  int histogram_bins = 10;      // bins of the coarse histogram between min and max
  int64_t max_labels = 256;     // list distinct values only when there are at most this many
};

struct VolumeSummary {
  int64_t voxels = 0;
  int64_t finite = 0;           // voxels counted below (NaN/Inf left out)
  int64_t nonzero = 0;
  double min = 0, max = 0, mean = 0, stddev = 0;
  std::array<double, 5> percentiles{};  // 1, 25, 50, 75, 99 %
  bool percentiles_exact = false;
  bool integer_valued = false;
  int64_t distinct = -1;        // number of distinct values for integer images, else -1
  std::vector<std::pair<int64_t, int64_t>> labels;  // (value, count) when distinct <= max_labels
  std::vector<int64_t> histogram;                   // histogram_bins counts over [min, max]
};

VolumeSummary summarize(const Volume& v, const VolumeSummaryParams& params = {});

}  // namespace hewmesh::io
