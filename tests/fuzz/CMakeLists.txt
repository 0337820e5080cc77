# libFuzzer targets for each volume reader and each mesh reader (clang only: -DHEWMESH_FUZZ=ON with CC=clang CXX=clang++).
# The readers are compiled again here, from the same sources, with coverage and ASan/UBSan, into a small
# library of their own, so the fuzz build needs nothing of host/ or tools/ to be built:
#   cmake --build build-fuzz --target hewmesh_fuzz_all
# tests/fuzz/run_fuzz.sh builds them, makes the seed corpus (make_fuzz_seeds) and runs each target.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "HEWMESH_FUZZ needs clang (CC=clang CXX=clang++)")
endif()
# Line tables only: enough for the sanitizers' reports (file:line per frame), a quarter less to compile than -g.
set(_fuzz_flags -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -gline-tables-only)
file(GLOB _io_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/engine/io/*.cpp)
add_library(hewmesh_io_fuzz STATIC ${_io_sources} ${PROJECT_SOURCE_DIR}/engine/core/volume.cpp
                                   ${PROJECT_SOURCE_DIR}/engine/core/error.cpp
                                   ${PROJECT_SOURCE_DIR}/engine/core/tissue_table.cpp)
target_include_directories(hewmesh_io_fuzz PUBLIC ${PROJECT_SOURCE_DIR}/engine/include)
target_link_libraries(hewmesh_io_fuzz PUBLIC Eigen3::Eigen PRIVATE hewmesh::nifti ZLIB::ZLIB fmt::fmt)
target_compile_definitions(hewmesh_io_fuzz PUBLIC HEWMESH_VERSION="${PROJECT_VERSION}")
target_compile_options(hewmesh_io_fuzz PUBLIC ${_fuzz_flags} PRIVATE -fsanitize=fuzzer-no-link)
target_link_options(hewmesh_io_fuzz PUBLIC -fsanitize=address,undefined)

add_custom_target(hewmesh_fuzz_all)
foreach(fmt nifti nrrd metaimage raw)
  add_executable(fuzz_${fmt} fuzz_reader.cpp)
  target_compile_definitions(fuzz_${fmt} PRIVATE HEWMESH_FUZZ_FORMAT="${fmt}")
  target_compile_options(fuzz_${fmt} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${fmt} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${fmt} PRIVATE hewmesh_io_fuzz)
  add_dependencies(hewmesh_fuzz_all fuzz_${fmt})
endforeach()
foreach(fmt vtu msh medit abaqus)
  add_executable(fuzz_${fmt} fuzz_mesh_reader.cpp)
  target_compile_definitions(fuzz_${fmt} PRIVATE HEWMESH_FUZZ_FORMAT="${fmt}")
  target_compile_options(fuzz_${fmt} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${fmt} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${fmt} PRIVATE hewmesh_io_fuzz)
  add_dependencies(hewmesh_fuzz_all fuzz_${fmt})
endforeach()
add_executable(make_fuzz_seeds make_fuzz_seeds.cpp)
target_link_libraries(make_fuzz_seeds PRIVATE hewmesh_io_fuzz)
add_dependencies(hewmesh_fuzz_all make_fuzz_seeds)

# The Zarr v2 / OME-Zarr reader (.zarray/.zattrs JSON and chunk codecs): tests/fuzz/run_fuzz.sh runs it with the others.
target_link_libraries(hewmesh_io_fuzz PUBLIC PkgConfig::BLOSC PkgConfig::ZSTD nlohmann_json::nlohmann_json TBB::tbb)
add_executable(fuzz_zarr fuzz_zarr.cpp)
target_compile_options(fuzz_zarr PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_zarr PRIVATE -fsanitize=fuzzer)
target_link_libraries(fuzz_zarr PRIVATE hewmesh_io_fuzz)
add_executable(make_zarr_seeds make_zarr_seeds.cpp)
target_link_libraries(make_zarr_seeds PRIVATE hewmesh_io_fuzz)
add_dependencies(hewmesh_fuzz_all fuzz_zarr make_zarr_seeds)
