# Benchmark programs (not tests): each tools/bench/bench_*.cpp is one executable on the engine. They print
# what they measure and never pass or fail on a time.
file(GLOB HEWMESH_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src IN LISTS HEWMESH_BENCH_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE hewmesh::engine ZLIB::ZLIB)
  hewmesh_warnings(${name})
endforeach()
