# Benchmark programs (not tests): each tools/bench/bench_*.cpp is one executable on the engine. They print
# what they measure and never pass or fail on a time.
file(GLOB HEWMESH_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src IN LISTS HEWMESH_BENCH_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE hewmesh::engine ZLIB::ZLIB)
  hewmesh_warnings(${name})
endforeach()

# bench_peers compares against CGAL Mesh_3 when CMake finds CGAL (Debian libcgal-dev, not needed
# otherwise) and against the tetgen program when it is on PATH at run time.
find_package(CGAL QUIET COMPONENTS ImageIO)
if(CGAL_FOUND AND TARGET CGAL::CGAL_ImageIO)
  target_link_libraries(bench_peers PRIVATE CGAL::CGAL CGAL::CGAL_ImageIO)
  target_compile_definitions(bench_peers PRIVATE HEWMESH_HAVE_CGAL=1)
  message(STATUS "bench_peers: with CGAL ${CGAL_VERSION}")
else()
  target_compile_definitions(bench_peers PRIVATE HEWMESH_HAVE_CGAL=0)
  message(STATUS "bench_peers: without CGAL (install libcgal-dev to compare with Mesh_3)")
endif()
