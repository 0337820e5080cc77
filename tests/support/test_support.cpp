#include "test_support.h"

#include <cstdio>
#include <cstdlib>
#include <iostream>

namespace hewmesh::test {

std::filesystem::path shared_data_dir() {
  if (const char* env = std::getenv("HEWMESH_SHARED_DATA"); env && *env) {
    std::filesystem::path p(env);
    return std::filesystem::is_directory(p) ? p : std::filesystem::path();
  }
  std::filesystem::path p = std::filesystem::path(HEWMESH_SOURCE_DIR) / ".." / "shared" / "data";
  std::error_code ec;
  if (std::filesystem::is_directory(p, ec)) return std::filesystem::weakly_canonical(p, ec);
  return {};
}

std::filesystem::path shared_data_file(const std::string& relative) {
  auto dir = shared_data_dir();
  if (dir.empty()) return {};
  auto p = dir / relative;
  return std::filesystem::exists(p) ? p : std::filesystem::path();
}

bool under_ctest() {
  const char* v = std::getenv("HEWMESH_CTEST");
  return v && std::string(v) == "1";
}

bool device_required() {
  const char* v = std::getenv("CI");
  return v && std::string(v) == "true";
}

void skip_under_ctest(const std::string& why) {
  std::cout << "SKIPPED: " << why << std::endl;
  std::fflush(stdout);
  std::_Exit(77);
}

std::filesystem::path scratch_dir(const std::string& name) {
  auto p = std::filesystem::path(HEWMESH_BINARY_DIR) / "test_scratch" / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

}  // namespace hewmesh::test
