#include <hewmesh/error.h>
#include <hewmesh/segment/segmentation_metrics.h>

#include <cmath>

namespace hewmesh::segment {

namespace {

// 1 where a voxel has a 6-neighbour with a different label.
std::vector<uint8_t> boundary_of(const LabelVolume& v) {
  const int64_t nx = v.grid.dims[0], ny = v.grid.dims[1], nz = v.grid.dims[2];
  std::vector<uint8_t> b(v.data.size(), 0);
  for (int64_t z = 0; z < nz; ++z)
    for (int64_t y = 0; y < ny; ++y)
      for (int64_t x = 0; x < nx; ++x) {
        const int64_t i = v.grid.index(x, y, z);
        const uint16_t l = v.data[static_cast<std::size_t>(i)];
        auto diff = [&](int64_t j) { return v.data[static_cast<std::size_t>(j)] != l; };
        if ((x > 0 && diff(i - 1)) || (x + 1 < nx && diff(i + 1)) || (y > 0 && diff(i - nx)) ||
            (y + 1 < ny && diff(i + nx)) || (z > 0 && diff(i - nx * ny)) || (z + 1 < nz && diff(i + nx * ny)))
          b[static_cast<std::size_t>(i)] = 1;
      }
  return b;
}

}  // namespace

SegmentationScores evaluate_segmentation(const LabelVolume& seg, const LabelVolume& truth, const LabelVolume* region,
                                         int classes, double br_radius) {
  if (seg.grid.dims != truth.grid.dims)
    fail(ErrorKind::InvalidInput, "segmentation and truth have different dimensions");
  if (region && region->grid.dims != seg.grid.dims)
    fail(ErrorKind::InvalidInput, "the evaluation mask's dimensions differ from the segmentation's");
  if (classes < 0 || classes > 65536) fail(ErrorKind::InvalidInput, "class count out of range");
  SegmentationScores s;
  // Dense index of each label: 0..classes-1 as they are, or (classes = 0) the labels present, ascending.
  std::vector<int32_t> dense(65536, -1);
  if (classes > 0) {
    for (int k = 0; k < classes; ++k) dense[static_cast<std::size_t>(k)] = k;
  } else {
    for (std::size_t i = 0; i < seg.data.size(); ++i)
      if (!region || region->data[i]) dense[truth.data[i]] = dense[seg.data[i]] = 0;
    for (std::size_t l = 0; l < dense.size(); ++l)
      if (dense[l] == 0) dense[l] = classes++;
  }
  for (std::size_t l = 0; l < dense.size(); ++l)
    if (dense[l] >= 0) s.labels.push_back(static_cast<uint16_t>(l));
  s.classes = classes;
  const auto C = static_cast<std::size_t>(classes);
  s.confusion.assign(C * C, 0);
  for (std::size_t i = 0; i < seg.data.size(); ++i) {
    if (region && !region->data[i]) continue;
    const int32_t t = dense[truth.data[i]], g = dense[seg.data[i]];
    if (t < 0 || g < 0)
      fail(ErrorKind::InvalidInput, "label " + std::to_string(t < 0 ? truth.data[i] : seg.data[i]) + " at voxel " +
                                        std::to_string(i) + " is outside [0, " + std::to_string(classes) + ")");
    ++s.confusion[static_cast<std::size_t>(t) * C + static_cast<std::size_t>(g)];
    ++s.evaluated;
  }
  int64_t correct = 0;
  for (std::size_t k = 0; k < C; ++k) correct += s.confusion[k * C + k];
  s.sa = s.evaluated ? 100.0 * double(correct) / double(s.evaluated) : 0.0;
  for (std::size_t k = 0; k < C; ++k) {
    int64_t rows = 0, cols = 0;
    for (std::size_t j = 0; j < C; ++j) {
      rows += s.confusion[k * C + j];
      cols += s.confusion[j * C + k];
    }
    s.dice.push_back(rows + cols ? 2.0 * double(s.confusion[k * C + k]) / double(rows + cols) : 1.0);
  }
  // Boundary recall.
  const std::vector<uint8_t> bt = boundary_of(truth), bs = boundary_of(seg);
  const int r = static_cast<int>(std::floor(br_radius));
  std::vector<std::array<int, 3>> ball;
  for (int z = -r; z <= r; ++z)
    for (int y = -r; y <= r; ++y)
      for (int x = -r; x <= r; ++x)
        if (x * x + y * y + z * z <= br_radius * br_radius) ball.push_back({x, y, z});
  const auto& g = seg.grid;
  for (int64_t z = 0; z < g.dims[2]; ++z)
    for (int64_t y = 0; y < g.dims[1]; ++y)
      for (int64_t x = 0; x < g.dims[0]; ++x) {
        const auto i = static_cast<std::size_t>(g.index(x, y, z));
        if (!bt[i] || (region && !region->data[i])) continue;
        ++s.truth_boundary;
        for (const auto& d : ball)
          if (g.contains(x + d[0], y + d[1], z + d[2]) && bs[static_cast<std::size_t>(g.index(x + d[0], y + d[1], z + d[2]))]) {
            ++s.boundary_hits;
            break;
          }
      }
  s.br = s.truth_boundary ? 100.0 * double(s.boundary_hits) / double(s.truth_boundary) : 100.0;
  return s;
}

double segmentation_coefficient_of_variation(std::span<const double> e) {
  if (e.empty()) return 0.0;
  double mean = 0;
  for (double v : e) mean += v;
  mean /= double(e.size());
  double var = 0;
  for (double v : e) var += (v - mean) * (v - mean);
  var /= double(e.size());
  return mean != 0 ? 100.0 * std::sqrt(var) / std::abs(mean) : 0.0;
}

}  // namespace hewmesh::segment
