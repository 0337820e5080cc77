cmake_minimum_required(VERSION 3.25)
project(hewmesh VERSION 0.1.0 LANGUAGES C CXX)

# hewmesh: image -> segmentation (HEWCVT-3D) -> tet/hex meshes -> GHO smoothing -> quality improvement.
# Dependencies come from Debian 12 packages only; nothing is downloaded at configure time.

option(HEWMESH_BUILD_TESTS  "Build the Catch2 test executables" ON)
option(HEWMESH_BUILD_VIEWER "Build hewmesh-view (GLFW + Vulkan + Dear ImGui)" ON)
option(HEWMESH_BUILD_BENCH  "Build the benchmark programs under tools/bench" ON)
option(HEWMESH_SANITIZE     "Build with address+undefined sanitizers" OFF)
option(HEWMESH_TSAN         "Build with ThreadSanitizer (TBB loops then run on one thread: see tests/sanitize)" OFF)
option(HEWMESH_FUZZ         "Build libFuzzer targets (needs clang)" OFF)
# HEWMESH_BUILD_PYTHON: the Python module, on by default when python3-dev and pybind11-dev are found.
include(python/cmake/HewmeshPython.cmake)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(HewmeshWarnings)

if(HEWMESH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(HEWMESH_TSAN)
  if(HEWMESH_SANITIZE)
    message(FATAL_ERROR "HEWMESH_TSAN and HEWMESH_SANITIZE cannot be combined (ThreadSanitizer excludes ASan)")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

find_package(Threads REQUIRED)
find_package(TBB REQUIRED CONFIG)
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(ZLIB REQUIRED)
find_package(NiftiLib REQUIRED MODULE)
find_package(CLI11 REQUIRED CONFIG)
find_package(nlohmann_json 3 REQUIRED CONFIG)
find_package(fmt REQUIRED CONFIG)
find_package(Vulkan REQUIRED)
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)  # libstb-dev: PNG writing for report pictures
# HEWMESH_MPI: `mpirun -np N hewmesh segment --stream` across ranks (pipeline/mpi_world.h); on by default
# when an MPI C library is found (Debian: libopenmpi-dev), and the build works without one.
find_package(MPI COMPONENTS C QUIET)
if(MPI_C_FOUND)
  option(HEWMESH_MPI "Build the MPI communicator (mpirun -np N hewmesh segment --stream)" ON)
else()
  option(HEWMESH_MPI "Build the MPI communicator (mpirun -np N hewmesh segment --stream)" OFF)
endif()
if(HEWMESH_MPI AND NOT MPI_C_FOUND)
  message(FATAL_ERROR "HEWMESH_MPI=ON but no MPI C library was found (Debian: apt-get install libopenmpi-dev)")
elseif(NOT HEWMESH_MPI)
  message(STATUS "HEWMESH_MPI: OFF (no MPI C library found, or turned off): hewmesh segment runs as one process only")
endif()

add_subdirectory(engine)
add_subdirectory(shaders)
add_subdirectory(host)
add_subdirectory(pipeline)  # the pipeline as a library: engine <- host <- pipeline <- tools, viewer
if(HEWMESH_BUILD_VIEWER)
  add_subdirectory(viewer)  # before tools: hewmesh links the viewer library when it is built
endif()
add_subdirectory(tools)
if(HEWMESH_BUILD_PYTHON)
  add_subdirectory(python)  # import hewmesh: the pipeline and the stages on numpy arrays
endif()
if(HEWMESH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
