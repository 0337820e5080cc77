// Progress and cancellation for long-running stages. A stage calls report(fraction, detail) as it goes
// (fraction in [0,1], detail a short human line such as "iteration 7: energy 0.0123") and
// check_cancelled() at safe points; the tool decides how to show it (progress bar, log lines, viewer).
// Both callbacks are optional; a default Progress does nothing.
#pragma once
#include <hewmesh/error.h>

#include <functional>
#include <string>

namespace hewmesh {

struct Progress {
  std::function<void(double fraction, const std::string& detail)> on_update;
  std::function<bool()> cancel_requested;

  void report(double fraction, const std::string& detail = {}) const {
    if (on_update) on_update(fraction, detail);
  }
  // Throws Error(Cancelled) when the user asked to stop.
  void check_cancelled() const {
    if (cancel_requested && cancel_requested()) fail(ErrorKind::Cancelled, "interrupted");
  }
};

}  // namespace hewmesh
