// A Progress for the tests of long stages: it records the fractions reported and counts the cancellation
// polls, and with cancel_at > 0 answers "cancel" from that poll on. Thread-safe (the improver's parts
// report from several threads).
#pragma once
#include <hewmesh/progress.h>

#include <cstdint>
#include <mutex>
#include <vector>

namespace hewmesh::test {

struct ProgressRecorder {
  int64_t cancel_at = 0;  // > 0: the poll (1-based) from which cancel_requested returns true
  std::mutex mutex;
  std::vector<double> fractions;
  int64_t polls = 0;

  Progress progress() {
    Progress p;
    p.on_update = [this](double f, const std::string&) {
      const std::lock_guard<std::mutex> lock(mutex);
      fractions.push_back(f);
    };
    p.cancel_requested = [this] {
      const std::lock_guard<std::mutex> lock(mutex);
      ++polls;
      return cancel_at > 0 && polls >= cancel_at;
    };
    return p;
  }

  // The fractions are in [0, 1], never decrease and end at 1.
  bool monotone_to_one() const {
    if (fractions.empty() || fractions.back() != 1.0) return false;
    for (std::size_t i = 0; i < fractions.size(); ++i)
      if (fractions[i] < 0 || fractions[i] > 1 || (i > 0 && fractions[i] < fractions[i - 1])) return false;
    return true;
  }
};

}  // namespace hewmesh::test
