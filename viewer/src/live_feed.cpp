#include "live_feed.h"

#include <hewmesh/error.h>

#include <GLFW/glfw3.h>

#include <exception>
#include <memory>
#include <thread>

namespace hewmesh::view {

void LiveFeed::wake() {
  if (attached_.load()) glfwPostEmptyEvent();  // thread-safe in GLFW 3.3
}

void LiveFeed::attach_window(bool attached) { attached_.store(attached); }

void LiveFeed::status(std::string line) {
  {
    std::lock_guard lock(mutex_);
    status_ = std::move(line);
  }
  wake();
}

void LiveFeed::image(const Volume& v) {
  {
    std::lock_guard lock(mutex_);
    image_ = v;
  }
  wake();
}

void LiveFeed::labels(const LabelVolume& l) {
  {
    std::lock_guard lock(mutex_);
    labels_ = l;
  }
  wake();
}

void LiveFeed::tet(const TetMesh& m) {
  {
    std::lock_guard lock(mutex_);
    tet_ = m;
    hex_.reset();
  }
  wake();
}

void LiveFeed::hex(const HexMesh& m) {
  {
    std::lock_guard lock(mutex_);
    hex_ = m;
    tet_.reset();
  }
  wake();
}

bool LiveFeed::take(Inputs& in, std::string& line) {
  std::lock_guard lock(mutex_);
  bool changed = false;
  if (image_) {
    in.image = std::move(*image_);
    image_.reset();
    changed = true;
  }
  if (labels_) {
    // Labels only show over an image on the same grid (a coarser meshing grid is not posted as labels).
    if (!in.image || in.image->grid.dims == labels_->grid.dims) in.labels = std::move(*labels_);
    labels_.reset();
    changed = true;
  }
  if (tet_) {
    in.mesh = std::move(*tet_);
    in.hex.reset();
    tet_.reset();
    changed = true;
  }
  if (hex_) {
    in.hex = std::move(*hex_);
    in.mesh.reset();
    hex_.reset();
    changed = true;
  }
  if (status_) {
    line = std::move(*status_);
    status_.reset();
  }
  return changed;
}

void run_live(const std::function<void(LiveFeed&)>& job, const ViewOptions& view, WindowOptions options,
              const std::function<void()>& on_window_closed) {
  options.live = true;
  options.job_done = false;
  LiveFeed feed;
  // Opened before the job starts, so that a missing display fails at once (Error(Device)).
  auto w = std::make_unique<Window>(Inputs{}, view, options);
  feed.attach_window(true);
  std::exception_ptr failure;
  std::atomic<bool> done{false};
  std::thread worker([&] {
    try {
      job(feed);
    } catch (...) {
      failure = std::current_exception();
    }
    done.store(true);
    feed.status({});  // wakes the window
  });
  bool told_done = false;
  std::string line;
  std::size_t drawn = 0;
  for (;;) {
    w->edit_inputs([&](Inputs& in) { return feed.take(in, line); });
    if (done.load() && !told_done) {
      told_done = true;
      if (failure) {
        try {
          std::rethrow_exception(failure);
        } catch (const std::exception& e) {
          line = std::string("the job failed: ") + e.what();
        }
      } else {
        line = "the job is done; close the window to exit";
      }
    }
    w->set_status(line, done.load());
    if (w->stop_requested()) feed.request_stop();
    if (!w->frame()) break;
    if (told_done && options.close_when_done) break;
    if (options.frames > 0 && ++drawn >= static_cast<std::size_t>(options.frames)) break;  // tests: close early
    glfwWaitEvents();
  }
  feed.attach_window(false);
  w.reset();  // the window goes away; a running job goes on
  if (!done.load() && on_window_closed) on_window_closed();
  worker.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace hewmesh::view
