// hewmesh improve MESH -o OUT [--target-min-dihedral D] [--max-passes N] [--report r.json]: tet quality
// improvement (engine/quality/improve_tet_mesh.h: smoothing, face swaps, edge removal) with the material
// interfaces kept on the input's. The input is checked first (check_tet_mesh; inverted tets are refused)
// and the output is checked again before anything is written; the report carries before/after quality
// with histograms, attempts/successes per operation per pass, the interface Hausdorff distance and seconds.
#include <hewmesh/error.h>
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/io/mesh_io.h>
#include <hewmesh/quality/improve_tet_mesh.h>
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/pipeline/mesh_postprocess.h>

#include <fmt/format.h>

#include <memory>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "terminal.h"

namespace hewmesh::tool {
namespace {

using json = nlohmann::json;

struct ImproveArgs {
  std::string in, out, report;
  double target_min_dihedral = 0;
  int max_passes = quality::ImproveTetMeshParams{}.max_passes;
  double volume_budget = quality::ImproveTetMeshParams{}.max_volume_change;
  bool restore_volumes = quality::ImproveTetMeshParams{}.restore_volumes;
  bool surface_offsets = quality::ImproveTetMeshParams{}.surface_offsets;
  int parts = quality::ImproveTetMeshParams{}.parts;
  int threads = quality::ImproveTetMeshParams{}.threads;
  int part_passes = quality::ImproveTetMeshParams{}.part_passes;
  std::vector<double> cleanup_targets{quality::ImproveTetMeshParams{}.cleanup_joe_liu,
                                      quality::ImproveTetMeshParams{}.cleanup_min_dihedral,
                                      quality::ImproveTetMeshParams{}.cleanup_max_dihedral};
  int cleanup_rounds = quality::ImproveTetMeshParams{}.cleanup_rounds;
};

json report_json(const ImproveArgs& a, const quality::ImproveTetMeshReport& r, double seconds) {
  json j = pipeline::improve_report_json(r);
  j["input"] = a.in;
  j["output"] = a.out;
  j["seconds"] = seconds;
  return j;
}

void run_improve(const GlobalOptions& g, const ImproveArgs& a) {
  const core::Stopwatch clock;
  const auto format = io::mesh_format(a.out);  // refuse a bad extension before the work
  const auto& ct = a.cleanup_targets;
  if (!(ct[0] > 0 && ct[0] <= 1) || !(ct[1] >= 0 && ct[1] < ct[2] && ct[2] <= 180))
    fail(ErrorKind::InvalidInput, fmt::format("--cleanup-targets {},{},{}: expected JL in (0, 1] and 0 <= MIN < MAX <= 180", ct[0], ct[1], ct[2]));
  const TetMesh m = io::read_tet_mesh(a.in);
  const auto chk = core::check_tet_mesh(m);
  if (!chk.ok()) fail(ErrorKind::InvalidInput, a.in + ": not a valid tet mesh: " + chk.summary());
  quality::ImproveTetMeshParams p;
  p.max_passes = a.max_passes;
  p.target_min_dihedral = a.target_min_dihedral;
  p.max_volume_change = a.volume_budget;
  p.restore_volumes = a.restore_volumes;
  p.surface_offsets = a.surface_offsets;
  p.parts = a.parts;
  p.threads = a.threads;
  p.part_passes = a.part_passes;
  p.cleanup_joe_liu = a.cleanup_targets[0];
  p.cleanup_min_dihedral = a.cleanup_targets[1];
  p.cleanup_max_dihedral = a.cleanup_targets[2];
  p.cleanup_rounds = a.cleanup_rounds;
  quality::ImproveTetMeshReport r;
  TetMesh out;
  try {
    out = quality::improve_tet_mesh(m, p, &r, interrupt_progress());
  } catch (const Error& e) {
    if (e.kind() != ErrorKind::InvalidInput) throw;
    fail(ErrorKind::InvalidInput, a.in + ": " + e.what());
  }
  if (interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");
  const auto after = core::check_tet_mesh(out);
  if (!after.ok()) fail(ErrorKind::Internal, "improvement broke the mesh; nothing written: " + after.summary());
  io::OutputSet outputs;  // the mesh and the report: both renamed into place at the end, or neither
  io::write_tet_mesh(out, a.out, format);
  const double seconds = clock.seconds();
  if (!a.report.empty()) {
    const std::string text = report_json(a, r, seconds).dump(2) + "\n";
    io::write_atomic(a.report, [&](std::ostream& os) { os << text; });
  }
  if (interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");
  outputs.commit();
  notice(g, fmt::format("{} -> {}: {} tets -> {}, dihedral {:.2f}..{:.2f} -> {:.2f}..{:.2f} deg, Joe-Liu min {:.4f} -> {:.4f}",
                        a.in, a.out, r.before.elements, r.after.elements, r.before.dihedral_min, r.before.dihedral_max,
                        r.after.dihedral_min, r.after.dihedral_max, r.before.joe_liu_min, r.after.joe_liu_min));
  notice(g, fmt::format("  {} passes ({}), interface Hausdorff {:.4f} mm, max volume change {:.4f}%, {:.2f} s",
                        r.passes.size(), r.stop_reason, r.interface_after.hausdorff, 100 * r.max_relative_volume_change,
                        seconds));
}

}  // namespace

void register_improve(CLI::App& app, GlobalOptions& g) {
  auto a = std::make_shared<ImproveArgs>();
  auto* cmd = app.add_subcommand("improve", "Improve tet quality (smoothing, face swaps, edge removal, edge splits, boundary cap removal) keeping the material interfaces");
  cmd->add_option("MESH", a->in, "input tet mesh (.vtu, .mesh)")->required();
  cmd->add_option("-o,--output", a->out, "output tet mesh (.vtu, .msh, .mesh, .inp)")->required();
  cmd->add_option("--target-min-dihedral", a->target_min_dihedral, "stop once the minimum dihedral angle reaches D degrees (0: run all passes)")
      ->check(CLI::Range(0.0, 70.0));
  cmd->add_option("--max-passes", a->max_passes, "passes of swaps + smoothing at most")->check(CLI::Range(1, 1000))->capture_default_str();
  cmd->add_option("--volume-budget", a->volume_budget, "per-material volume drift the surface moves and cap removals may accumulate (relative)")
      ->check(CLI::Range(0.0, 0.05))->capture_default_str();
  cmd->add_flag("--restore-volumes,!--no-restore-volumes", a->restore_volumes,
               "after every pass give each material its input volume back by tiny normal offsets of its surface "
               "vertices (so the volume budget bounds one pass's drift, not the whole run's); on by default");
  cmd->add_flag("--surface-offsets,!--no-surface-offsets", a->surface_offsets,
               "move the surface and curve vertices of the tets still bad after the other operations along the "
               "interface normal, within the interface deviation gate; on by default");
  cmd->add_option("--parts", a->parts,
                  "improve a mesh of at least 500 k tets as this many slabs at once, then the bands round their cuts "
                  "(1: the whole mesh at once); the result depends on this, not on --threads")
      ->check(CLI::Range(1, 64))->capture_default_str();
  cmd->add_option("--threads", a->threads, "threads for the parts (0: one per hardware thread)")
      ->check(CLI::Range(0, 256))->capture_default_str();
  cmd->add_option("--part-passes", a->part_passes, "passes at most in the slabs of --parts (0: --max-passes); the bands and the cleanup use --max-passes")
      ->check(CLI::Range(0, 1000))->capture_default_str();
  cmd->add_option("--cleanup-targets", a->cleanup_targets,
                  "JL,MIN,MAX: the cleanup improves again the regions round the tets with Joe-Liu below JL or a dihedral angle outside [MIN, MAX] degrees")
      ->expected(3)->delimiter(',')->capture_default_str();
  cmd->add_option("--cleanup-rounds", a->cleanup_rounds, "cleanup rounds at most (0: none)")->check(CLI::Range(0, 100))->capture_default_str();
  cmd->add_option("--report", a->report, "write a JSON report (before/after quality and histograms, operations per pass, interface Hausdorff, seconds)");
  cmd->callback([&g, a] { run_improve(g, *a); });
}

}  // namespace hewmesh::tool
