// The hewmesh command's subcommands. Each cmd_*.cpp registers one subcommand on the CLI11 app; the
// callbacks parse options, call engine/host functions and write files and reports. No algorithms here.
#pragma once
#include <CLI/CLI.hpp>
#include <string>

namespace hewmesh::pipeline {
class Communicator;
}

namespace hewmesh::tool {

// Options shared by every subcommand (declared on the top-level app, which falls through to them).
struct GlobalOptions {
  std::string device = "auto";  // auto | gpu | cpu  (env HEWMESH_DEVICE when not given)
  bool quiet = false;
  bool verbose = false;
  pipeline::Communicator* world = nullptr;  // the MPI ranks under mpirun (pipeline/mpi_world.h), else one process
};

void register_run(CLI::App& app, GlobalOptions& g);
void register_info(CLI::App& app, GlobalOptions& g);
void register_mesh(CLI::App& app, GlobalOptions& g);
void register_quality(CLI::App& app, GlobalOptions& g);
void register_check(CLI::App& app, GlobalOptions& g);
void register_bench(CLI::App& app, GlobalOptions& g);
void register_convert(CLI::App& app, GlobalOptions& g);
void register_segment(CLI::App& app, GlobalOptions& g);  // segment, evaluate, stability
void register_smooth(CLI::App& app, GlobalOptions& g);
void register_improve(CLI::App& app, GlobalOptions& g);
void register_report(CLI::App& app, GlobalOptions& g);  // report.html from a run's report.json

}  // namespace hewmesh::tool
