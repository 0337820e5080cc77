# The hewmesh command: argument parsing, progress display and printing; the pipeline and the device
# policy are hewmesh::pipeline's. No algorithms live here.
file(GLOB HEWMESH_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hewmesh/*.cpp)
add_executable(hewmesh ${HEWMESH_TOOL_SOURCES})
target_link_libraries(hewmesh PRIVATE hewmesh::pipeline hewmesh::host hewmesh::engine CLI11::CLI11 TBB::tbb fmt::fmt nlohmann_json::nlohmann_json)
hewmesh_warnings(hewmesh)
# With the viewer built, `hewmesh run` draws its pictures with it and `--view` opens a live window.
if(TARGET hewmesh::view)
  target_link_libraries(hewmesh PRIVATE hewmesh::view)
  target_compile_definitions(hewmesh PRIVATE HEWMESH_HAVE_VIEWER=1)
else()
  target_compile_definitions(hewmesh PRIVATE HEWMESH_HAVE_VIEWER=0)
endif()
if(HEWMESH_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
