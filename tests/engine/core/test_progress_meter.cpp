// ProgressMeter (core/progress_meter.h): what a long stage's Progress sees.
#include <catch2/catch.hpp>
#include <hewmesh/core/progress_meter.h>
#include <hewmesh/error.h>

#include <atomic>
#include <thread>
#include <vector>

#include "progress_recorder.h"

using namespace hewmesh;

TEST_CASE("reported fractions are clamped to [0, 1], never decrease, and reach the Progress at most once per "
          "interval except the last",
          "[core][progress]") {
  test::ProgressRecorder rec;
  {
    core::ProgressMeter meter(rec.progress(), 3600);  // an interval no test outlasts
    meter.report(0.5);
    meter.report(0.7);  // within the interval: dropped
    meter.report(1.5);  // clamped to 1, and 1 always passes
  }
  CHECK(rec.fractions == std::vector<double>{0.5, 1.0});
  test::ProgressRecorder all;
  {
    core::ProgressMeter meter(all.progress(), 0);
    for (double f : {-1.0, 0.2, 0.1, 0.6}) meter.report(f);
  }
  CHECK(all.fractions == std::vector<double>{0.0, 0.2, 0.2, 0.6});
}

TEST_CASE("a part maps its fraction onto its share of the stage's", "[core][progress]") {
  test::ProgressRecorder rec;
  core::ProgressMeter meter(rec.progress(), 0);
  core::ProgressMeter inner(meter.part(0.5, 0.75), 0);
  inner.report(0);
  inner.report(0.5);
  inner.report(1);
  CHECK(rec.fractions == std::vector<double>{0.5, 0.625, 0.75});
}

TEST_CASE("once a poll has seen a cancel request, every check on every thread throws without asking again",
          "[core][progress]") {
  test::ProgressRecorder rec;
  rec.cancel_at = 3;
  core::ProgressMeter meter(rec.progress());
  meter.check_cancelled();
  meter.check_cancelled();
  CHECK_THROWS_AS(meter.check_cancelled(), Error);
  std::atomic<int> thrown{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&] {
      core::ProgressMeter child(meter.cancellation());
      try {
        child.check_cancelled();
      } catch (const Error& e) {
        if (e.kind() == ErrorKind::Cancelled) ++thrown;
      }
    });
  for (auto& t : threads) t.join();
  CHECK(thrown == 4);
  CHECK(rec.polls == 3);
}

TEST_CASE("an empty Progress gives empty parts: nothing is called and nothing throws", "[core][progress]") {
  core::ProgressMeter meter(Progress{});
  CHECK_FALSE(meter.reporting());
  CHECK_FALSE(meter.cancellable());
  const Progress part = meter.part(0, 1);
  CHECK_FALSE(part.on_update);
  CHECK_FALSE(part.cancel_requested);
  CHECK_FALSE(meter.cancellation().cancel_requested);
  meter.report(0.5);
  CHECK_NOTHROW(meter.check_cancelled());
}
