// Private to run_pipeline: the hex stage, in order after the tet stages (mesh_hex_stage) or beside
// them on a thread and device context of its own (HexBeside).
#pragma once
#include <hewmesh/flow/smooth_hex_interfaces.h>

#include <atomic>
#include <exception>
#include <memory>
#include <thread>

#include "run_state.h"

namespace hewmesh::pipeline::detail {

// The hex mesh of the run with its files written and its report sections (smooth_hex: null without a
// flow). Reads only its arguments, so it can run beside the tet stages.
struct HexResult {
  HexMesh hex;
  nlohmann::json mesh_hex, smooth_hex;
  std::string summary;
};

// names: how the files name the tissues (RunState::write).
HexResult make_hex(const PipelineParams& p, const LabelVolume& labels, const LabelVolume& mesh_labels, const flow::SurfaceFlowFn& flow,
                   const std::filesystem::path& dir, const io::MeshWriteOptions& names, const Progress& progress);

// The mesh_hex stage in order: make_hex on the run's device, adopted into s.
StageEnd mesh_hex_stage(RunState& s, const Progress& progress);

// The hex stage beside the tet stages, on a thread and device context of its own (a context's command
// pool is not shared across threads): the tet stages leave part of the cores idle (the flow's host
// steps, the serial parts of meshing and writing), and the hex mesh needs only the labels. Its Progress
// carries only cancellation (hooks.cancel_requested, or this object going away): the observer of the
// mesh_hex stage starts at join(), which adopts the result into s or rethrows the thread's error. The
// destructor asks the thread to stop at its next check and waits for it, so an error in the tet stages
// never leaves it running.
class HexBeside {
 public:
  // Throws Error(Device) when the flow needs a device and no second context opens.
  explicit HexBeside(const RunState& s);
  HexBeside(const HexBeside&) = delete;
  HexBeside& operator=(const HexBeside&) = delete;
  ~HexBeside();
  StageEnd join(RunState& s);

 private:
  std::unique_ptr<gpu::Context> ctx_;
  flow::SurfaceFlowFn flow_;
  std::atomic<bool> abandoned_{false};
  HexResult result_;
  std::exception_ptr error_;
  double seconds_ = 0;
  double started_ = 0;  // seconds since the run started
  std::jthread thread_;  // last: joined before the members it writes are destroyed
};

}  // namespace hewmesh::pipeline::detail
