# hewmesh::engine: pure C++ (no Vulkan header anywhere below engine/). Data types, every algorithm's CPU
# reference, topology work and quality metrics. Sources: engine/src (core types) and one folder per area
# (engine/io, engine/segment, engine/mesh, engine/flow, engine/quality, engine/reduce), one algorithm per
# .h/.cpp pair; public headers live in engine/include/hewmesh/<area>/.
file(GLOB_RECURSE HEWMESH_ENGINE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/reduce/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/segment/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/mesh/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/flow/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/quality/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/report/*.cpp)
add_library(hewmesh_engine STATIC ${HEWMESH_ENGINE_SOURCES})
add_library(hewmesh::engine ALIAS hewmesh_engine)
target_include_directories(hewmesh_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hewmesh_engine
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE TBB::tbb hewmesh::nifti ZLIB::ZLIB PkgConfig::STB fmt::fmt nlohmann_json::nlohmann_json)
target_compile_definitions(hewmesh_engine PUBLIC HEWMESH_VERSION="${PROJECT_VERSION}")
hewmesh_warnings(hewmesh_engine)
# Enforce the architecture: the engine must not see Vulkan.
file(GLOB_RECURSE _engine_all CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(f IN LISTS _engine_all)
  file(STRINGS ${f} _vk REGEX "#include[ \t]*[<\"]vulkan/")
  if(_vk)
    message(FATAL_ERROR "${f} includes a Vulkan header; engine/ must stay pure C++")
  endif()
endforeach()
