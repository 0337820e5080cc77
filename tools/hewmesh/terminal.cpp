#include "terminal.h"

#include <hewmesh/io/atomic_write.h>

#include <fmt/format.h>

#include "live.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <mutex>
#include <semaphore.h>
#include <thread>
#include <unistd.h>

namespace hewmesh::tool {

namespace {
std::atomic<int> g_interrupts{0};
sem_t g_first_signal;  // posted by the first SIGINT/SIGTERM, waited for by the deadline thread

// The time a command has after the first signal to reach a safe point before it is stopped anyway.
constexpr auto kGrace = std::chrono::milliseconds(500);

void write_stderr(const char* msg, std::size_t n) {
  ssize_t r = write(STDERR_FILENO, msg, n);
  (void)r;
}

// Unlinks the temporaries in flight (after any rename of a set in progress) and exits with 130.
[[noreturn]] void abort_now() {
  io::abort_renames();
  for (int i = 0; i < 200 && io::committing(); ++i) usleep(5000);
  io::remove_pending_temporaries();
  _exit(130);
}

extern "C" void on_signal(int) {
  if (g_interrupts.fetch_add(1) >= 1) abort_now();
  static const char msg[] = "\nhewmesh: interrupted; stopping at the next safe point (again to abort now)\n";
  write_stderr(msg, sizeof(msg) - 1);
  sem_post(&g_first_signal);
}

// The deadline: a stage with no safe point for kGrace after the first signal (a reader, a writer, a
// measure) is stopped here, so that every command ends within a second; files already renamed into
// place are kept, temporaries removed.
void deadline_thread() {
  while (sem_wait(&g_first_signal) != 0) {
  }
  std::this_thread::sleep_for(kGrace);
  static const char msg[] = "hewmesh: error: interrupted (stopped between safe points)\n";
  write_stderr(msg, sizeof(msg) - 1);
  abort_now();
}

// " ~12 s left" from the elapsed seconds and the fraction done; empty until 2% are done and at the end.
std::string time_left(double elapsed, double fraction) {
  if (fraction <= 0.02 || fraction >= 1.0) return {};
  const double left = elapsed * (1 - fraction) / fraction;
  if (left < 90) return fmt::format(" ~{:.0f} s left", std::max(1.0, std::ceil(left)));
  return fmt::format(" ~{:.0f} min left", left / 60);
}

}  // namespace

void install_interrupt_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    sem_init(&g_first_signal, 0, 0);
    std::thread(deadline_thread).detach();
  });
  struct sigaction sa{};
  sa.sa_handler = &on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool interrupt_requested() { return g_interrupts.load() > 0; }

bool cancel_requested() {
  const auto& stop = live_hooks().stop_requested;
  return interrupt_requested() || (stop && stop());
}

Progress interrupt_progress() {
  Progress p;
  p.cancel_requested = [] { return cancel_requested(); };
  return p;
}

void notice(const GlobalOptions& g, const std::string& line) {
  if (!g.quiet) std::fprintf(stderr, "%s\n", line.c_str());
}

StageProgress::StageProgress(const GlobalOptions& g, std::string stage, std::string unit)
    : g_(g), stage_(std::move(stage)), unit_(std::move(unit)), tty_(isatty(STDERR_FILENO) == 1) {
  if (g_.quiet) return;
  if (!tty_) std::fprintf(stderr, "[%s] started\n", stage_.c_str());
  ticker_ = std::jthread([this](std::stop_token stop) { tick(stop); });
}

StageProgress::~StageProgress() {
  if (ticker_.joinable()) {
    ticker_.request_stop();
    ticker_.join();
  }
  if (!finished_ && tty_ && !g_.quiet && last_draw_ > 0) std::fputc('\n', stderr);
}

// Redraws a line that no update has refreshed for a while: every second on a terminal, every 2 s in
// plain mode, once the stage has run a second.
void StageProgress::tick(std::stop_token stop) {
  const double period = tty_ ? 1.0 : 2.0;
  std::unique_lock lock(mu_);
  while (!stop.stop_requested()) {
    wake_.wait_for(lock, stop, std::chrono::milliseconds(250), [] { return false; });
    if (stop.stop_requested() || finished_) return;
    const double now = clock_.seconds();
    if (now >= 1.0 && now - last_draw_ >= period) draw();
  }
}

void StageProgress::draw() {
  const double elapsed = clock_.seconds();
  const std::string left = time_left(elapsed, fraction_);
  const int percent = static_cast<int>(std::max(0.0, fraction_) * 100 + 0.5);
  if (tty_ && fraction_ < 0) {
    std::fprintf(stderr, "\r\033[K%-9s running %6.1fs", stage_.c_str(), elapsed);
    std::fflush(stderr);
  } else if (tty_) {
    int width = 24, filled = static_cast<int>(std::max(0.0, fraction_) * width + 0.5);
    std::string bar(static_cast<std::size_t>(std::clamp(filled, 0, width)), '#');
    bar.resize(static_cast<std::size_t>(width), '.');
    std::string rate = unit_.empty() || elapsed <= 0 ? "" : " " + std::to_string(static_cast<int>(updates_ / elapsed)) + " " + unit_ + "/s";
    std::fprintf(stderr, "\r\033[K%-9s [%s] %3d%% %6.1fs%s%s  %s", stage_.c_str(), bar.c_str(), percent, elapsed, left.c_str(),
                 rate.c_str(), detail_.c_str());
    std::fflush(stderr);
  } else if (fraction_ < 0) {
    std::fprintf(stderr, "[%s] running, %.1fs\n", stage_.c_str(), elapsed);
  } else {
    std::fprintf(stderr, "[%s] %3d%% %.1fs%s %s\n", stage_.c_str(), percent, elapsed, left.c_str(), detail_.c_str());
  }
  last_draw_ = elapsed;
}

void StageProgress::update(double fraction, const std::string& detail) {
  std::lock_guard lock(mu_);
  ++updates_;
  const double now = clock_.seconds();
  fraction_ = fraction;
  detail_ = detail;
  if (const auto& live = live_hooks().status; live && (fraction >= 1.0 || last_live_ < 0 || now - last_live_ > 0.1)) {
    live(fmt::format("{}: {:.0f}%  {}", stage_, 100 * fraction, detail));
    last_live_ = now;
  }
  if (g_.quiet || finished_) return;
  const double since_draw = now - last_draw_;
  if (tty_) {
    if (since_draw < 0.1 && fraction < 1.0) return;
  } else {
    // Plain lines: every detail line when --verbose, else at most one every 2 s or per 25%.
    bool step = static_cast<int>(fraction * 4) != static_cast<int>(last_fraction_ * 4);
    if (!g_.verbose && !step && since_draw < 2.0) return;
  }
  draw();
  last_fraction_ = fraction;
}

void StageProgress::finish(const std::string& summary, double elapsed) {
  {
    std::lock_guard lock(mu_);
    finished_ = true;
  }
  if (ticker_.joinable()) {
    ticker_.request_stop();
    ticker_.join();
  }
  if (elapsed < 0) elapsed = clock_.seconds();
  if (const auto& live = live_hooks().status) live(fmt::format("{}: done in {:.1f} s  {}", stage_, elapsed, summary));
  if (g_.quiet) return;
  std::string s = summary.empty() ? "done" : summary;
  if (tty_) std::fprintf(stderr, "\r\033[K%-9s done in %.1f s  %s\n", stage_.c_str(), elapsed, s.c_str());
  else std::fprintf(stderr, "[%s] done in %.1f s: %s\n", stage_.c_str(), elapsed, s.c_str());
}

}  // namespace hewmesh::tool
