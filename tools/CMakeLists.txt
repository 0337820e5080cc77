# The hewmesh command: argument parsing, files, progress and reports. No algorithms live here.
file(GLOB HEWMESH_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hewmesh/*.cpp)
add_executable(hewmesh ${HEWMESH_TOOL_SOURCES})
target_link_libraries(hewmesh PRIVATE hewmesh::host hewmesh::engine CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
hewmesh_warnings(hewmesh)
if(HEWMESH_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
