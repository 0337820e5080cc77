#include <hewmesh/error.h>
#include <hewmesh/segment/intensities.h>

#include <cmath>

namespace hewmesh::segment {

Intensities::Intensities(std::size_t n, double max) : codes_(n, 0) {
  HEWMESH_ASSERT(max > 0 && std::isfinite(max), "intensity range must be positive and finite");
  step_ = static_cast<float>(max / kMaxCode);
  inv_step_ = 1.0 / double(step_);
}

Intensities encode_intensities(std::span<const float> values, double max) {
  Intensities out(values.size(), max);
  for (std::size_t i = 0; i < values.size(); ++i) out.set(i, values[i]);
  return out;
}

std::vector<float> decode_intensities(IntensityView v) {
  std::vector<float> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out[i] = v[i];
  return out;
}

}  // namespace hewmesh::segment
