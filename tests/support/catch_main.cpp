// The Catch2 main of every hewmesh test executable. Before running, it sets the environment the tests
// expect when the runner did not (catch_discover_tests can forward only one ENVIRONMENT entry):
// validation layers on, an XDG_RUNTIME_DIR for the Vulkan loader, and the Python that sees Debian's
// nibabel/meshio (HEWMESH_PYTHON, found at configure time).
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <cstdlib>
#include <memory>

#if defined(__SANITIZE_THREAD__)
#include <tbb/global_control.h>
#endif

int main(int argc, char* argv[]) {
  setenv("HEWMESH_VALIDATION", "1", 0);
  setenv("XDG_RUNTIME_DIR", "/tmp", 0);
  setenv("HEWMESH_PYTHON", HEWMESH_TEST_PYTHON, 0);
#if defined(__SANITIZE_THREAD__)
  // Debian's libtbb is not instrumented: ThreadSanitizer does not see its task hand-offs and reports
  // races on data every TBB loop hands between threads (tests/sanitize/README.md shows them). TBB loops
  // therefore run on the calling thread; the project's own threads (the improver's parts, the pipeline's
  // hex stage beside the tet stages and its writers) are what this build checks.
  static const auto one_tbb_thread =
      std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, 1);
#endif
  return Catch::Session().run(argc, argv);
}
