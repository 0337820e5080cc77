# hewmesh::engine: pure C++ (no Vulkan header anywhere below engine/). Data types, every algorithm's CPU
# reference, topology work and quality metrics, one algorithm per .h/.cpp pair. Folders, lowest first:
# core (the ground floor: types, measures, topology, invariant checkers), io, reduce, segment, quality,
# mesh, flow, picture; public headers live in engine/include/hewmesh/<folder>/.
file(GLOB_RECURSE HEWMESH_ENGINE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/reduce/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/segment/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/mesh/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/flow/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/quality/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/picture/*.cpp)
# Zarr chunk codecs (Debian libblosc-dev, libzstd-dev); zlib comes from ZLIB::ZLIB.
pkg_check_modules(BLOSC REQUIRED IMPORTED_TARGET GLOBAL blosc)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET GLOBAL libzstd)
add_library(hewmesh_engine STATIC ${HEWMESH_ENGINE_SOURCES})
add_library(hewmesh::engine ALIAS hewmesh_engine)
target_include_directories(hewmesh_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hewmesh_engine
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE TBB::tbb hewmesh::nifti ZLIB::ZLIB PkgConfig::STB fmt::fmt nlohmann_json::nlohmann_json
          PkgConfig::BLOSC PkgConfig::ZSTD)
target_compile_definitions(hewmesh_engine PUBLIC HEWMESH_VERSION="${PROJECT_VERSION}")
hewmesh_warnings(hewmesh_engine)
# Enforce the architecture: no Vulkan in the engine, and no include from a lower folder to a higher one
# (the order is declared once, in cmake/CheckEngineLayers.cmake).
include(CheckEngineLayers)
hewmesh_check_engine_layers(${CMAKE_CURRENT_SOURCE_DIR})
