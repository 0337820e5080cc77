#include <hewmesh/segment/cvt_convergence.h>

#include <cmath>

namespace hewmesh::segment {

bool energy_converged(double previous, double current, double tolerance, double* relative_change) {
  double r = 0;
  if (std::isfinite(previous)) r = previous > 0 ? std::abs(current - previous) / previous : 0.0;
  if (relative_change) *relative_change = r;
  return std::isfinite(previous) && r < tolerance;
}

bool bias_still_moving(const SegmentParams& p, int iteration, std::span<const int64_t> changed_history,
                       int64_t clustered) {
  if (!p.bias || iteration > p.bias_iterations || changed_history.empty()) return false;
  return double(changed_history.back()) > 1e-3 * double(clustered);
}

bool energy_cycle_converged(std::span<const double> history, double tolerance) {
  const std::size_t n = history.size();
  if (n < 3) return false;
  const double a = history[n - 3], b = history[n - 1];
  return a > 0 && std::abs(b - a) / a < tolerance;
}

}  // namespace hewmesh::segment
