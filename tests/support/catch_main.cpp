// The Catch2 main of every hewmesh test executable. Before running, it sets the environment the tests
// expect when the runner did not (catch_discover_tests can forward only one ENVIRONMENT entry):
// validation layers on, an XDG_RUNTIME_DIR for the Vulkan loader, and the Python that sees Debian's
// nibabel/meshio (HEWMESH_PYTHON, found at configure time).
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <cstdlib>

int main(int argc, char* argv[]) {
  setenv("HEWMESH_VALIDATION", "1", 0);
  setenv("XDG_RUNTIME_DIR", "/tmp", 0);
  setenv("HEWMESH_PYTHON", HEWMESH_TEST_PYTHON, 0);
  return Catch::Session().run(argc, argv);
}
