// bench_cancel_latency: how soon each long stage would honour a cancel request. Every stage runs on the
// meshes of a `hewmesh run` output directory with a Progress that never cancels but records when it is
// polled; the longest stretch of work between two polls (process CPU seconds, so a loaded machine does not
// inflate it) bounds the wait between a cancel request and the stage's Error(Cancelled).
//   bench_cancel_latency RUN_DIR [--threads N] [--only a,b,...]
// RUN_DIR holds labels.nii.gz and tet_raw.vtu (hewmesh run -o RUN_DIR); the labels are meshed on the
// run's default grid (step 3). --threads 1 (the default) runs TBB on one thread, so that a parallel loop's
// CPU seconds are its wall seconds on one core (an upper bound for two); the improver's parts still run
// on their own threads. --only picks stages: dual_contour_tet, dual_contour_tet_adaptive, smooth_interfaces,
// improve_tet_mesh, mesh_hex, mesh_hex_smoothed, mesh_hex_octree, smooth_hex_interfaces, mesh_hex_adaptive.
// Stages run in the pipeline's order on shared meshes: improve_tet_mesh improves the smoothed mesh when
// smooth_interfaces ran before it, and smooth_hex_interfaces smooths the octree mesh. Prints one line per
// stage: wall and CPU seconds, polls, reports and the longest CPU stretch between polls.
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/flow/gho_flow_float.h>
#include <hewmesh/flow/smooth_hex_interfaces.h>
#include <hewmesh/flow/smooth_interfaces.h>
#include <hewmesh/io/mesh_io.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/mesh/downsample_labels.h>
#include <hewmesh/mesh/dual_contour_tet.h>
#include <hewmesh/mesh/dual_contour_tet_adaptive.h>
#include <hewmesh/mesh/mesh_hex.h>
#include <hewmesh/mesh/mesh_hex_adaptive.h>
#include <hewmesh/mesh/mesh_hex_octree.h>
#include <hewmesh/quality/improve_tet_mesh.h>

#include <tbb/global_control.h>
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <mutex>
#include <string>

using namespace hewmesh;

namespace {

double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// A Progress that records the polls and reports of one stage.
class PollLog {
 public:
  Progress progress() {
    Progress p;
    p.cancel_requested = [this] {
      const std::lock_guard<std::mutex> lock(mutex_);
      stretch();
      ++polls_;
      return false;
    };
    p.on_update = [this](double, const std::string&) {
      const std::lock_guard<std::mutex> lock(mutex_);
      ++reports_;
    };
    return p;
  }
  void print(const char* stage) {
    stretch();
    std::printf("%-28s %8.2f s wall %8.2f s cpu  %9ld polls  %4ld reports  longest stretch %.3f s cpu (at %.2f s)\n", stage,
                wall_.seconds(), process_cpu_seconds() - cpu0_, polls_, reports_, longest_, longest_at_);
    std::fflush(stdout);
  }

 private:
  void stretch() {
    const double c = process_cpu_seconds();
    if (c - last_ > longest_) longest_ = c - last_, longest_at_ = wall_.seconds();
    last_ = c;
  }
  std::mutex mutex_;
  core::Stopwatch wall_;
  double cpu0_ = process_cpu_seconds(), last_ = cpu0_, longest_ = 0, longest_at_ = 0;
  long polls_ = 0, reports_ = 0;
};

flow::GhoFlowReport float_flow(SurfaceMesh& s, const flow::GhoFlowParams& p, const Progress& pr) {
  return flow::smooth_surface_float(s, p, 1024, pr);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_cancel_latency RUN_DIR [--threads N] [--only a,b,...]\n");
    return 2;
  }
  const std::string dir = argv[1];
  int threads = 1;
  std::string only;
  for (int i = 2; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--only")) only = argv[i + 1];
  }
  tbb::global_control parallelism(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(std::max(1, threads)));
  const auto want = [&](const char* stage) { return only.empty() || ("," + only + ",").find(std::string(",") + stage + ",") != std::string::npos; };
  const auto run = [&](const char* stage, const std::function<void(const Progress&)>& f) {
    if (!want(stage)) return;
    PollLog log;
    f(log.progress());
    log.print(stage);
  };
  const LabelVolume labels = mesh::downsample_labels(io::read_labels(dir + "/labels.nii.gz"), 3);
  TetMesh tets = io::read_tet_mesh(dir + "/tet_raw.vtu");
  run("dual_contour_tet", [&](const Progress& p) { mesh::dual_contour_tet(labels, {}, nullptr, p); });
  run("dual_contour_tet_adaptive", [&](const Progress& p) { mesh::dual_contour_tet_adaptive(labels, {}, nullptr, p); });
  run("smooth_interfaces", [&](const Progress& p) { flow::smooth_interfaces_with(tets, {}, float_flow, p); });
  run("improve_tet_mesh", [&](const Progress& p) { quality::improve_tet_mesh(tets, {}, nullptr, p); });
  run("mesh_hex", [&](const Progress& p) { mesh::mesh_hex(labels, {}, nullptr, p); });
  run("mesh_hex_smoothed", [&](const Progress& p) { flow::mesh_hex_smoothed(labels, {}, {}, float_flow, nullptr, nullptr, p); });
  HexMesh octree;
  run("mesh_hex_octree", [&](const Progress& p) { octree = mesh::mesh_hex_octree(labels, {}, nullptr, p); });
  if (!octree.hexes.empty())
    run("smooth_hex_interfaces", [&](const Progress& p) { flow::smooth_hex_interfaces_with(octree, {}, float_flow, p); });
  run("mesh_hex_adaptive", [&](const Progress& p) { mesh::mesh_hex_adaptive(labels, {}, nullptr, p); });
  return 0;
}
