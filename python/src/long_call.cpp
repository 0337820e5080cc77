#include "long_call.h"

#include <hewmesh/error.h>

namespace hewmesh::python {

namespace {
constexpr double kPollSeconds = 0.1;
constexpr double kUpdateSeconds = 0.05;
}  // namespace

LongCall::LongCall(py::object callback) : callback_(std::move(callback)), caller_(std::this_thread::get_id()) {
  if (!callback_.is_none() && !PyCallable_Check(callback_.ptr()))
    fail(ErrorKind::InvalidInput, "progress: expected a callable (stage, fraction, detail) or None");
}

LongCall::~LongCall() = default;

Progress LongCall::progress(const std::string& stage) {
  Progress p;
  p.on_update = [this, stage](double fraction, const std::string& detail) { update(stage, fraction, detail); };
  p.cancel_requested = [this] { return cancel_requested(); };
  return p;
}

bool LongCall::cancel_requested() {
  if (stop_.load()) return true;
  if (std::this_thread::get_id() != caller_) return false;  // only the main thread runs signal handlers
  const double now = clock_.seconds();
  if (now - last_poll_ < kPollSeconds) return false;
  last_poll_ = now;
  py::gil_scoped_acquire gil;
  if (PyErr_CheckSignals() != 0) save_error();
  return stop_.load();
}

void LongCall::update(const std::string& stage, double fraction, const std::string& detail) {
  if (callback_.is_none() || stop_.load()) return;
  {
    std::lock_guard lock(mu_);
    const double now = clock_.seconds();
    const bool first = stage != last_stage_;
    if (!first && fraction < 1.0 && now - last_update_ < kUpdateSeconds) return;
    last_stage_ = stage;
    last_update_ = now;
  }
  py::gil_scoped_acquire gil;
  try {
    callback_(stage, fraction, detail);
  } catch (py::error_already_set& e) {
    e.restore();
    save_error();
  }
}

void LongCall::notice(const std::string& line) {
  py::gil_scoped_acquire gil;
  try {
    py::module_::import("logging").attr("getLogger")("hewmesh").attr("info")(line);
  } catch (py::error_already_set& e) {
    e.restore();
    save_error();
  }
}

void LongCall::check_cancelled(const std::string& where) {
  if (cancel_requested()) fail(ErrorKind::Cancelled, "interrupted " + where);
}

void LongCall::save_error() {
  py::error_already_set e;  // fetches and clears the error indicator
  std::lock_guard lock(mu_);
  if (!error_) error_.emplace(std::move(e));
  stop_ = true;
}

void LongCall::raise_saved() {
  std::optional<py::error_already_set> e;
  {
    std::lock_guard lock(mu_);
    e.swap(error_);
  }
  if (e) throw std::move(*e);
}

}  // namespace hewmesh::python
