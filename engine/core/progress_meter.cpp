#include <hewmesh/core/progress_meter.h>

#include <algorithm>

namespace hewmesh::core {

void ProgressMeter::report(double fraction, const std::string& detail) {
  if (!progress_.on_update) return;
  const std::lock_guard<std::mutex> lock(mutex_);
  const double f = std::max(last_fraction_, std::clamp(fraction, 0.0, 1.0));
  if (reported_ && f < 1 && since_report_.seconds() < min_interval_) return;
  last_fraction_ = f;
  reported_ = true;
  since_report_.restart();
  progress_.on_update(f, detail);
}

bool ProgressMeter::poll_cancelled() {
  if (!progress_.cancel_requested) return false;
  if (cancelled_.load(std::memory_order_relaxed)) return true;
  const std::lock_guard<std::mutex> lock(mutex_);
  if (!cancelled_.load(std::memory_order_relaxed) && progress_.cancel_requested())
    cancelled_.store(true, std::memory_order_relaxed);
  return cancelled_.load(std::memory_order_relaxed);
}

void ProgressMeter::check_cancelled() {
  if (poll_cancelled()) fail(ErrorKind::Cancelled, "interrupted");
}

Progress ProgressMeter::part(double lo, double hi) {
  Progress p;
  if (progress_.on_update)
    p.on_update = [this, lo, hi](double f, const std::string& detail) { report(lo + std::clamp(f, 0.0, 1.0) * (hi - lo), detail); };
  if (progress_.cancel_requested) p.cancel_requested = [this] { return poll_cancelled(); };
  return p;
}

Progress ProgressMeter::cancellation() {
  Progress p;
  if (progress_.cancel_requested) p.cancel_requested = [this] { return poll_cancelled(); };
  return p;
}

}  // namespace hewmesh::core
