// How the hewmesh tool talks to a person: per-stage progress (a bar with stage, percent, elapsed time,
// an estimate of the time left and rate on a terminal; plain log lines when stderr is not a TTY),
// notices, and interrupt handling.
#pragma once
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/progress.h>

#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

#include "commands.h"

namespace hewmesh::tool {

// One stage's line on stderr (nothing under --quiet). A terminal shows a bar, redrawn on each update
// and every second; plain mode prints "[stage] started", progress lines (every detail with --verbose,
// else one per 25% or when 2 s have passed, and at least every 2 s while the stage runs) and the done
// line. Both show the elapsed time and, from the fraction f once f > 2%, the time left, elapsed·(1−f)/f.
// update() may be called from any thread.
class StageProgress {
 public:
  // unit names what `rate` counts per second in the bar (e.g. "it" for iterations); empty: no rate.
  StageProgress(const GlobalOptions& g, std::string stage, std::string unit = {});
  StageProgress(const StageProgress&) = delete;
  StageProgress& operator=(const StageProgress&) = delete;
  ~StageProgress();
  void update(double fraction, const std::string& detail);
  // Ends the stage line ("done in 3.2 s" or the given summary).
  // elapsed >= 0: the seconds to show instead of the time since construction (a stage run elsewhere).
  void finish(const std::string& summary = {}, double elapsed = -1);

 private:
  void draw();  // with mu_ held
  void tick(std::stop_token stop);

  const GlobalOptions& g_;
  std::string stage_, unit_;
  core::Stopwatch clock_;
  std::mutex mu_;
  std::condition_variable_any wake_;
  double last_draw_ = 0, last_live_ = -1;  // clock_ seconds
  double fraction_ = -1, last_fraction_ = -1;  // -1: no update yet
  std::string detail_;
  long updates_ = 0;
  bool tty_ = false, finished_ = false;
  std::jthread ticker_;  // last: stopped before the members it reads are destroyed
};

// A line for the person on stderr, unless --quiet.
void notice(const GlobalOptions& g, const std::string& line);

// SIGINT/SIGTERM: the first sets a flag that cancel_requested() reports (Progress::check_cancelled()
// turns it into Error(Cancelled) at the next safe point); a second, or 0.5 s without reaching a safe
// point, removes the temporaries in flight (waiting for a set being renamed into place) and exits with
// 130. main() installs them for every command; calling again does nothing more.
void install_interrupt_handlers();
bool interrupt_requested();
// The interrupt flag, or the live window's Stop button (live.h).
bool cancel_requested();
// A Progress that reports nothing and is cancelled by cancel_requested(), for engine calls.
Progress interrupt_progress();

}  // namespace hewmesh::tool
