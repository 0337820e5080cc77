// hewmesh: CVT-based segmentation of 3D images and multi-material tet/hex meshing.
#include <hewmesh/error.h>
#include <hewmesh/pipeline/mpi_world.h>

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <cstdio>
#include <exception>
#include <memory>
#include <new>
#include <stdexcept>

#include "commands.h"
#include "terminal.h"

int main(int argc, char** argv) {
  using namespace hewmesh;
  CLI::App app{"hewmesh " HEWMESH_VERSION ": 3D image -> HEWCVT-3D segmentation -> tet/hex meshes", "hewmesh"};
  app.set_version_flag("--version", "hewmesh " HEWMESH_VERSION);
  app.require_subcommand(0, 1);
  app.fallthrough();
  tool::GlobalOptions g;
  app.add_option("--device", g.device, "compute device: auto (GPU, else lavapipe, else CPU), gpu (a Vulkan device is required), cpu (CPU reference, no Vulkan)")
      ->check(CLI::IsMember({"auto", "gpu", "cpu"}))
      ->envname("HEWMESH_DEVICE");
  // --threads: every parallel loop of the engine and the tools (TBB's limit, and the default thread count
  // of the stages that take one); results that are meant to be thread-independent are the same for any N.
  std::unique_ptr<tbb::global_control> thread_limit;
  app.add_option_function<int>(
         "--threads",
         [&thread_limit](const int& n) {
           thread_limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                                static_cast<std::size_t>(n));
         },
         "threads to use (default: all hardware threads)")
      ->check(CLI::Range(1, 1024))
      ->envname("HEWMESH_THREADS")
      ->trigger_on_parse();
  app.add_flag("-q,--quiet", g.quiet, "print only errors");
  app.add_flag("-v,--verbose", g.verbose, "print more detail");

  tool::register_run(app, g);
  tool::register_info(app, g);
  tool::register_mesh(app, g);
  tool::register_quality(app, g);
  tool::register_check(app, g);
  tool::register_bench(app, g);
  tool::register_convert(app, g);
  tool::register_segment(app, g);
  tool::register_smooth(app, g);
  tool::register_improve(app, g);
  tool::register_report(app, g);

  // Under an MPI launcher (mpirun) the ranks' world, MPI_Init now and MPI_Finalize on return; one process
  // otherwise (pipeline/mpi_world.h). Before the signal handlers, so that hewmesh's are the ones in place.
  const std::unique_ptr<pipeline::Communicator> world = pipeline::open_world();
  g.world = world.get();
  tool::install_interrupt_handlers();  // every command: Ctrl-C and SIGTERM end it with 130 within a second
  try {
    app.parse(argc, argv);
    if (app.get_subcommands().empty()) {
      std::fputs(app.help().c_str(), stdout);
      return 0;
    }
    // A signal that came after the command's last safe point: its outputs are complete, but the user
    // asked to stop, and the exit code says so.
    if (tool::interrupt_requested()) fail(ErrorKind::Cancelled, "interrupted");
  } catch (const CLI::ParseError& e) {
    int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  } catch (const Error& e) {
    // An error every rank throws alike (a collective step failed) is printed once, by rank 0.
    if (!dynamic_cast<const pipeline::AgreedError*>(&e) || pipeline::launcher_rank() == 0)
      std::fprintf(stderr, "hewmesh: error: %s\n", e.what());
    return exit_code(e.kind());
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "hewmesh: error: out of memory\n");
    return 2;
  } catch (const std::length_error&) {  // an allocation larger than any vector can hold
    std::fprintf(stderr, "hewmesh: error: out of memory (an allocation beyond the address space)\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hewmesh: internal error: %s\n", e.what());
    return 70;
  }
  return 0;
}
