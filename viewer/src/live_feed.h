// Live mode: a job (hewmesh run --view, hewmesh segment --view) runs on a worker thread and posts what
// it has made so far to a LiveFeed; the window, on the main thread as GLFW requires, sleeps in
// glfwWaitEvents until a post (glfwPostEmptyEvent) or the person wakes it: no busy waiting. Closing the
// window lets the job finish (it goes on printing its progress); the panel's "Stop the job" button asks
// it to stop at its next safe point, as Ctrl-C does.
#pragma once
#include "session.h"
#include "window.h"

#include <atomic>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

namespace hewmesh::view {

class LiveFeed {
 public:
  // Called from the job's thread; each copies what it is given and wakes the window.
  void status(std::string line);
  void image(const Volume& v);
  void labels(const LabelVolume& l);
  void tet(const TetMesh& m);
  void hex(const HexMesh& m);
  // True once the person pressed "Stop the job".
  bool stop_requested() const { return stop_.load(); }

  // The window side: moves the pending changes into `in` and `line`; false when nothing changed.
  bool take(Inputs& in, std::string& line);
  void request_stop() { stop_.store(true); }
  void attach_window(bool attached);  // while attached, posts wake the window's event loop

 private:
  void wake();
  std::mutex mutex_;
  std::optional<Volume> image_;
  std::optional<LabelVolume> labels_;
  std::optional<TetMesh> tet_;
  std::optional<HexMesh> hex_;
  std::optional<std::string> status_;
  std::atomic<bool> stop_{false}, attached_{false};
};

// Opens the window first (so a missing display fails before the job starts: Error(Device)), then runs
// job(feed) on a worker thread while the window shows what it posts. Returns when the job has ended and
// the window is closed (or was closed earlier: on_window_closed is called then, on the main thread). An
// exception from the job is re-thrown here. options.frames > 0 closes the window after that many frames
// as if the person had closed it (tests).
void run_live(const std::function<void(LiveFeed&)>& job, const ViewOptions& view, WindowOptions options,
              const std::function<void()>& on_window_closed = {});

}  // namespace hewmesh::view
