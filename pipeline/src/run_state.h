// Private to run_pipeline: the state one run carries from stage to stage, the stage runner (observer,
// Progress, time, the stage's name on its errors) and the mesh files written beside the later stages.
#pragma once
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/gpu/context.h>
#include <hewmesh/mesh/tissue_sizes.h>
#include <hewmesh/pipeline/run_pipeline.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace hewmesh::pipeline::detail {

// Files written on threads of their own while the next stages run (the writers are atomic, so an
// interrupted run still leaves no half-written file).
class BesideWrites {
 public:
  BesideWrites() = default;
  BesideWrites(const BesideWrites&) = delete;
  BesideWrites& operator=(const BesideWrites&) = delete;
  ~BesideWrites() { wait_quietly(); }
  // Starts job; `stage` names the stage in its error.
  void add(const std::string& stage, std::function<void()> job);
  // Waits for every job, rethrowing the first error as Error(kind, "stage <name>: ...").
  void finish();
  // Waits for every job, dropping their errors (on the way out of a failed run).
  void wait_quietly() noexcept;

 private:
  std::vector<std::pair<std::string, std::future<void>>> jobs_;
};

struct RunState {
  RunState(const PipelineParams& params, const PipelineHooks& h, PipelineReport& r)
      : p(params), hooks(h), report(r), dir(params.output_dir) {}
  const PipelineParams& p;
  const PipelineHooks& hooks;
  PipelineReport& report;
  std::filesystem::path dir;
  Volume image;
  bool image_given = false;  // image came in memory (run_pipeline's Volume overload); load takes it
  LabelVolume labels;
  LabelVolume mesh_labels;  // labels on the meshing grid (mesh_step)
  int mesh_step = 3;        // p.mesh_step resolved (resolve_mesh_step) once the input's grid is known
  core::TissueTable tissues;   // what the labels are called (empty: numbers only), set with the labels
  io::MeshWriteOptions write;  // how the mesh files name them
  TetMesh tet;
  // The tet mesh before a smoothing that took the tissues to the segmentation's volumes
  // (segmentation_volumes): improve_tet smooths it again without them when the improver then misses its
  // bounds. Empty otherwise.
  std::optional<TetMesh> tet_before_targets;
  HexMesh hex;
  std::unique_ptr<gpu::Context> ctx;
  BesideWrites writes;
  core::Stopwatch clock;  // since the run started: the stages' start times in the report
  nlohmann::json& json() { return report.json; }
};

// How a stage body ends: the observer's summary line, and the seconds to report when they are not the
// body's own wall time (the hex stage beside the tet stages: its thread's time).
struct StageEnd {
  std::string summary;
  double seconds = -1;
  bool overlapped = false;  // ran beside other stages (report totals.overlapped_stages)
  double started = -1;      // seconds since the run started, when not the body's own start (the hex beside)
};

// Runs one stage: Error(Cancelled) before it starts if cancellation was asked for; then the observer
// (hooks.stage_started) and the stage's Progress (its updates to the observer, cancellation from
// hooks.cancel_requested) around body(progress); any error is rethrown naming the stage; the stage's
// time goes to report.stages, totals.stage_seconds and totals.stages (in run order, with its start).
void run_stage(RunState& s, const std::string& name, const std::function<StageEnd(const Progress&)>& body);

// Error(Cancelled) when hooks.cancel_requested says so.
void check_cancelled(const PipelineHooks& hooks, const std::string& where);

// The mesh files of a base name: base.vtu, then base.<format> for each of params.formats.
std::vector<std::string> mesh_files(const PipelineParams& p, const std::string& base);

// Throws Error(Internal) naming `what` when m breaks the tet mesh invariants (check_tet_mesh).
void require_valid(const TetMesh& m, const std::string& what);

// The stages (run_pipeline.h lists them). Each gets its stage's Progress.
StageEnd load_input(RunState& s, const Progress& progress);
StageEnd segment_image(RunState& s, const Progress& progress);
StageEnd reuse_labels(RunState& s, const Progress& progress);
StageEnd make_mesh_grid(RunState& s, const Progress& progress);
StageEnd mesh_tet(RunState& s, const Progress& progress);
// params.tet_sizes parsed, names by the tissues the run will have (empty when none are asked); throws
// Error(InvalidInput) naming the item, or when sizes are asked without adaptive tets.
mesh::TissueSizes tet_sizes(const PipelineParams& p);
StageEnd reuse_tet(RunState& s, const Progress& progress);
StageEnd smooth_tet(RunState& s, const Progress& progress);
StageEnd improve_tet(RunState& s, const Progress& progress);
StageEnd write_tet(RunState& s, const Progress& progress);
StageEnd write_pictures(RunState& s, const Progress& progress);

}  // namespace hewmesh::pipeline::detail
