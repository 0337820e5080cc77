// ProgressMeter: a long stage's side of hewmesh::Progress (progress.h). The stage reports its own fraction
// of the work in [0, 1] and checks for cancellation through the meter, which
//   - keeps the fractions passed on to its Progress monotone and within [0, 1],
//   - passes at most one report per min_interval seconds on (the first, and any at fraction 1, always),
//   - may be used from several threads at once: reports and cancellation polls are serialised, and once a
//     poll has seen a cancel request every later check_cancelled() on any thread throws without polling.
// part(lo, hi) gives a callee a Progress of its own for its share [lo, hi] of this stage's fraction;
// cancellation() one that only forwards cancel requests.
// With an empty Progress (no callbacks) every call returns at once and part() is empty too, so a stage
// run without progress costs nothing and computes the same.
//
// check_cancelled() throws Error(Cancelled) (progress.h); callers place it between local operations, so
// a cancelled stage leaves no operation half-applied and simply produces no output.
#pragma once
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/progress.h>

#include <atomic>
#include <mutex>
#include <string>
#include <utility>

namespace hewmesh::core {

class ProgressMeter {
 public:
  // min_interval: seconds between two reports passed on.
  explicit ProgressMeter(Progress progress, double min_interval = 0.1)
      : progress_(std::move(progress)), min_interval_(min_interval) {}
  ProgressMeter(const ProgressMeter&) = delete;
  ProgressMeter& operator=(const ProgressMeter&) = delete;

  // Whether anything listens (worth building a detail string for).
  bool reporting() const { return static_cast<bool>(progress_.on_update); }
  bool cancellable() const { return static_cast<bool>(progress_.cancel_requested); }

  // fraction of this stage's work done, in [0, 1] (clamped), with a short detail line.
  void report(double fraction, const std::string& detail = {});
  // Throws Error(Cancelled) when a cancel was requested.
  void check_cancelled();
  // The Progress of a callee doing the share [lo, hi] of this stage's fraction (0 <= lo <= hi <= 1):
  // its fraction f is reported here as lo + f·(hi − lo). It refers to this meter, which must outlive
  // the callee's use of it.
  Progress part(double lo, double hi);
  // A Progress that forwards only the cancellation (for a callee whose own fractions mean nothing here).
  Progress cancellation();

 private:
  bool poll_cancelled();  // asks the Progress (once it said yes, no more)

  Progress progress_;
  double min_interval_;
  std::mutex mutex_;
  std::atomic<bool> cancelled_{false};
  double last_fraction_ = 0;
  bool reported_ = false;
  Stopwatch since_report_;
};

}  // namespace hewmesh::core
