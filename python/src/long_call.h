// One long call from Python into the engine or the pipeline.
//
// run(work) releases the GIL and runs work() on the calling thread. While it runs:
//  * progress(stage) gives the engine a Progress whose updates go to the Python callback
//    callback(stage, fraction, detail), the GIL taken for the call, from whatever thread reports;
//    a stage's first and last (fraction >= 1) updates always, the others at most every 0.05 s;
//  * cancel_requested() is true once a Ctrl-C arrived: on the calling thread it takes the GIL and runs
//    PyErr_CheckSignals() at most every 0.1 s (other threads see the flag that check sets), and it is
//    also true once the callback raised;
//  * notice(line) logs a line for the person on the "hewmesh" logger (level INFO).
// When work ends, by returning or by throwing, the Python exception that stopped it (the KeyboardInterrupt
// PyErr_CheckSignals raised, or the callback's) is raised in its place; without one an engine Error
// propagates to the translator (errors.h), Error(Cancelled) as KeyboardInterrupt.
//
// Engine stages that take no Progress yet are cancelled at their edges: call_stage() checks
// cancellation before and after the stage and hands the stage its Progress, the one place where each
// such stage will get it.
#pragma once
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/progress.h>

#include <pybind11/pybind11.h>

#include <atomic>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>

namespace hewmesh::python {

namespace py = pybind11;

class LongCall {
 public:
  // callback: None or a callable (stage: str, fraction: float, detail: str).
  explicit LongCall(py::object callback);
  LongCall(const LongCall&) = delete;
  LongCall& operator=(const LongCall&) = delete;
  ~LongCall();

  template <class F>
  auto run(F&& work) -> decltype(work()) {
    using R = decltype(work());
    if constexpr (std::is_void_v<R>) {
      released([&] { work(); });
    } else {
      std::optional<R> result;
      released([&] { result.emplace(work()); });
      return std::move(*result);
    }
  }

  Progress progress(const std::string& stage);
  bool cancel_requested();
  void update(const std::string& stage, double fraction, const std::string& detail);
  void notice(const std::string& line);
  // Error(Cancelled) when cancel_requested(); `where` ends its message ("interrupted before smooth").
  void check_cancelled(const std::string& where);

  // The stage body with its Progress, cancellation checked before and after.
  template <class F>
  auto call_stage(const std::string& stage, F&& body) -> decltype(body(std::declval<const Progress&>())) {
    check_cancelled("before " + stage);
    const Progress p = progress(stage);
    if constexpr (std::is_void_v<decltype(body(p))>) {
      body(p);
      check_cancelled("after " + stage);
    } else {
      auto r = body(p);
      check_cancelled("after " + stage);
      return r;
    }
  }

 private:
  template <class F>
  void released(F&& f) {
    try {
      py::gil_scoped_release release;
      f();
    } catch (...) {
      raise_saved();  // the GIL is held again here
      throw;
    }
    raise_saved();
  }
  // Raises (as error_already_set) the Python exception that stopped the call, if any.
  void raise_saved();
  // Keeps the first Python exception; called with the GIL held.
  void save_error();

  py::object callback_;
  std::thread::id caller_;
  std::atomic<bool> stop_{false};
  std::mutex mu_;  // guards error_, last_stage_, last_update_
  std::optional<py::error_already_set> error_;
  std::string last_stage_;
  double last_update_ = -1;
  double last_poll_ = 0;  // calling thread only
  core::Stopwatch clock_;
};

}  // namespace hewmesh::python
