#include "run_state.h"

#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/error.h>

namespace hewmesh::pipeline::detail {

void BesideWrites::add(const std::string& stage, std::function<void()> job) {
  jobs_.emplace_back(stage, std::async(std::launch::async, std::move(job)));
}

void BesideWrites::finish() {
  std::exception_ptr first;
  for (auto& [stage, f] : jobs_) {
    try {
      f.get();
    } catch (const Error& e) {
      if (!first) first = std::make_exception_ptr(Error(e.kind(), "stage " + stage + ": " + e.what()));
    } catch (...) {
      if (!first) first = std::current_exception();
    }
  }
  jobs_.clear();
  if (first) std::rethrow_exception(first);
}

void BesideWrites::wait_quietly() noexcept {
  for (auto& job : jobs_)
    if (job.second.valid()) job.second.wait();
  jobs_.clear();
}

void check_cancelled(const PipelineHooks& hooks, const std::string& where) {
  if (hooks.cancel_requested && hooks.cancel_requested()) fail(ErrorKind::Cancelled, "interrupted " + where);
}

void run_stage(RunState& s, const std::string& name, const std::function<StageEnd(const Progress&)>& body) {
  check_cancelled(s.hooks, "before stage " + name);
  core::Stopwatch clock;
  const double started = s.clock.seconds();
  StageEnd end;
  try {
    StageObserver observer = s.hooks.stage_started ? s.hooks.stage_started(name) : StageObserver{};
    Progress progress;
    progress.on_update = observer.progress;
    progress.cancel_requested = s.hooks.cancel_requested;
    end = body(progress);
    if (end.seconds < 0) end.seconds = clock.seconds();
    if (observer.finished) observer.finished(end.summary, end.seconds);
  } catch (const Error& e) {
    if (e.kind() == ErrorKind::Cancelled) throw Error(ErrorKind::Cancelled, "interrupted during stage " + name);
    throw Error(e.kind(), "stage " + name + ": " + e.what());
  }
  s.report.stages.push_back({name, end.seconds, end.overlapped});
  nlohmann::json& totals = s.json()["totals"];
  totals["stage_seconds"][name] = end.seconds;
  if (end.overlapped) totals["overlapped_stages"].push_back(name);
  totals["stages"].push_back({{"name", name},
                              {"start_seconds", end.started >= 0 ? end.started : started},
                              {"seconds", end.seconds},
                              {"overlapped", end.overlapped}});
}

std::vector<std::string> mesh_files(const PipelineParams& p, const std::string& base) {
  std::vector<std::string> files = {base + ".vtu"};
  for (const std::string& ext : p.formats) {
    if (ext != "msh" && ext != "mesh" && ext != "inp" && ext != "vtu")
      fail(ErrorKind::InvalidInput, "mesh format " + ext + ": expected msh, mesh, inp or vtu");
    if (ext != "vtu") files.push_back(base + "." + ext);
  }
  return files;
}

void require_valid(const TetMesh& m, const std::string& what) {
  auto c = core::check_tet_mesh(m);
  if (!c.ok()) fail(ErrorKind::Internal, what + ": the tet mesh breaks its invariants: " + c.summary());
}

}  // namespace hewmesh::pipeline::detail
