#include <hewmesh/mesh/downsample_labels.h>

#include <hewmesh/error.h>

#include <algorithm>
#include <string>
#include <vector>

namespace hewmesh::mesh {

LabelVolume downsample_labels(const LabelVolume& labels, int step) {
  if (step < 1 || step > 16) fail(ErrorKind::InvalidInput, "mesh step must be in 1..16, got " + std::to_string(step));
  if (step == 1) return labels;
  const auto& d = labels.grid.dims;
  Grid g;
  for (int a = 0; a < 3; ++a) {
    auto sa = static_cast<std::size_t>(a);
    g.dims[sa] = (d[sa] + step - 1) / step;
    g.spacing[sa] = labels.grid.spacing[sa] * step;
  }
  // Voxel index i of the coarse grid sits at fine index step·i + (step − 1)/2.
  Eigen::Matrix4d scale = Eigen::Matrix4d::Identity();
  for (int a = 0; a < 3; ++a) {
    scale(a, a) = step;
    scale(a, 3) = 0.5 * (step - 1);
  }
  g.voxel_to_world = labels.grid.voxel_to_world * scale;
  g.sform_code = labels.grid.sform_code;
  g.qform_code = labels.grid.qform_code;
  LabelVolume out(g);
  uint16_t max_label = 0;
  for (uint16_t l : labels.data) max_label = std::max(max_label, l);
  std::vector<int> votes(static_cast<std::size_t>(max_label) + 1, 0);
  std::vector<uint16_t> seen;
  for (int64_t z = 0; z < g.dims[2]; ++z)
    for (int64_t y = 0; y < g.dims[1]; ++y)
      for (int64_t x = 0; x < g.dims[0]; ++x) {
        seen.clear();
        for (int64_t k = z * step; k < std::min(d[2], (z + 1) * step); ++k)
          for (int64_t j = y * step; j < std::min(d[1], (y + 1) * step); ++j)
            for (int64_t i = x * step; i < std::min(d[0], (x + 1) * step); ++i) {
              uint16_t l = labels.at(i, j, k);
              if (votes[l]++ == 0) seen.push_back(l);
            }
        uint16_t best = seen[0];
        for (uint16_t l : seen)
          if (votes[l] > votes[best] || (votes[l] == votes[best] && l < best)) best = l;
        for (uint16_t l : seen) votes[l] = 0;
        out.at(x, y, z) = best;
      }
  return out;
}

}  // namespace hewmesh::mesh
