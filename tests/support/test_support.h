// Helpers shared by hewmesh tests: where the shared real data lives, skipping cleanly without it,
// and scratch folders.
#pragma once
#include <filesystem>
#include <string>

namespace hewmesh::test {

// ../shared/data beside the source tree (or $HEWMESH_SHARED_DATA); empty path if absent.
std::filesystem::path shared_data_dir();
// A path inside shared data; empty if the file is absent (then HEWMESH_SKIP with a clear message).
std::filesystem::path shared_data_file(const std::string& relative);
// Skip the current test with a message. Under ctest (HEWMESH_CTEST=1) the process exits with 77,
// which ctest reports as "Skipped"; when the test binary is run by hand it only prints and returns
// through the SKIP_TEST macro.
[[noreturn]] void skip_under_ctest(const std::string& why);
bool under_ctest();
// True when CI=true: a test that needs a Vulkan device (lavapipe in CI) fails there instead of skipping.
bool device_required();
// A fresh empty scratch folder for one test.
std::filesystem::path scratch_dir(const std::string& name);

}  // namespace hewmesh::test

#define HEWMESH_SKIP(why)                                                \
  do {                                                                   \
    if (::hewmesh::test::under_ctest()) ::hewmesh::test::skip_under_ctest(why); \
    WARN("SKIPPED: " << (why));                                          \
    return;                                                              \
  } while (0)

// For a missing Vulkan device: HEWMESH_SKIP, except under CI (CI=true), where the test fails, so that
// the GPU tests are never skipped there unnoticed.
#define HEWMESH_SKIP_NO_DEVICE(why)                                                  \
  do {                                                                               \
    if (::hewmesh::test::device_required()) FAIL((why) << " (CI=true: a Vulkan device is required)"); \
    HEWMESH_SKIP(why);                                                               \
  } while (0)
