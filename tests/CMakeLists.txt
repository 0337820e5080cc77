# Catch2 v2 tests, one file per algorithm, named for the property they check; tests/engine/<folder> mirrors
# engine/<folder>. One executable per library
# (test_engine, test_host, test_pipeline) plus command-line tests (tests/cli). Each Catch2 test case is
# its own ctest entry (catch_discover_tests). Tests that need ../shared/data skip with exit code 77 when it is absent.
find_package(Catch2 2 REQUIRED CONFIG)
include(Catch)
# Real readers (nibabel, meshio, jsonschema) are Debian packages for the system Python; a python3 earlier
# on PATH (pyenv, a venv) would not see them, so tests use this interpreter ($HEWMESH_PYTHON).
find_program(HEWMESH_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT HEWMESH_PYTHON)
  find_program(HEWMESH_PYTHON NAMES python3)
endif()

add_library(hewmesh_test_main STATIC support/catch_main.cpp support/test_support.cpp)
target_include_directories(hewmesh_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(hewmesh_test_main PUBLIC Catch2::Catch2 hewmesh::engine)
target_compile_definitions(hewmesh_test_main PUBLIC
  HEWMESH_SOURCE_DIR="${PROJECT_SOURCE_DIR}" HEWMESH_BINARY_DIR="${PROJECT_BINARY_DIR}"
  HEWMESH_TEST_PYTHON="${HEWMESH_PYTHON}")

set(HEWMESH_TEST_ENV "HEWMESH_CTEST=1;XDG_RUNTIME_DIR=/tmp;HEWMESH_VALIDATION=1;HEWMESH_PYTHON=${HEWMESH_PYTHON}")
# Each entry runs its test case by name with -w NoTests, so that a name the registration mangles (a ';'
# splits it into two entries that match nothing) fails instead of passing with "No tests ran".
# catch_discover_tests forwards only the first ENVIRONMENT entry; the test main sets the others itself
# (support/catch_main.cpp).
set(HEWMESH_CATCH_TEST_ENV "HEWMESH_CTEST=1")

file(GLOB_RECURSE HEWMESH_ENGINE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/engine/*.cpp)
add_executable(test_engine ${HEWMESH_ENGINE_TESTS})
target_link_libraries(test_engine PRIVATE hewmesh_test_main hewmesh::engine PkgConfig::STB)
# tests/engine/<folder>/ mirrors engine/<folder>/; the shared fixtures (shapes, meshes, phantoms) stay in tests/engine.
target_include_directories(test_engine PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/engine)
hewmesh_warnings(test_engine)
catch_discover_tests(test_engine EXTRA_ARGS -w NoTests TEST_PREFIX "engine: "
  PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "${HEWMESH_CATCH_TEST_ENV}")

# The ThreadSanitizer run (tests/sanitize/run_tsan.sh) needs only the engine tests of the project's own
# threads (the improver's parts and cancellation, the flow's sums at several thread counts): this target
# has just their files, so the TSan build compiles no other engine test. Not built by default.
set(HEWMESH_ENGINE_THREAD_TESTS engine/flow/test_flow_arrays.cpp engine/quality/test_improve_tet_mesh.cpp)
add_executable(test_engine_threads EXCLUDE_FROM_ALL ${HEWMESH_ENGINE_THREAD_TESTS})
target_link_libraries(test_engine_threads PRIVATE hewmesh_test_main hewmesh::engine)
target_include_directories(test_engine_threads PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/engine)

file(GLOB HEWMESH_HOST_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/host/*.cpp)
add_executable(test_host ${HEWMESH_HOST_TESTS})
target_link_libraries(test_host PRIVATE hewmesh_test_main hewmesh::host hewmesh::engine)
hewmesh_warnings(test_host)
catch_discover_tests(test_host EXTRA_ARGS -w NoTests TEST_PREFIX "host: "
  PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "${HEWMESH_CATCH_TEST_ENV}")

file(GLOB HEWMESH_PIPELINE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pipeline/*.cpp)
add_executable(test_pipeline ${HEWMESH_PIPELINE_TESTS})
target_link_libraries(test_pipeline PRIVATE hewmesh_test_main hewmesh::pipeline hewmesh::host hewmesh::engine)
# The report writer's private pieces (html_text.h, svg_plot.h, report_model.h) are tested directly.
target_include_directories(test_pipeline PRIVATE ${PROJECT_SOURCE_DIR}/pipeline/src)
hewmesh_warnings(test_pipeline)
catch_discover_tests(test_pipeline EXTRA_ARGS -w NoTests TEST_PREFIX "pipeline: "
  PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "${HEWMESH_CATCH_TEST_ENV}")

# Command-line tests: each tests/cli/test_*.sh is run with the hewmesh binary and the source dir.
file(GLOB HEWMESH_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_*.sh)
foreach(t IN LISTS HEWMESH_CLI_TESTS)
  get_filename_component(n ${t} NAME_WE)
  add_test(NAME "cli: ${n}" COMMAND bash ${t} $<TARGET_FILE:hewmesh> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/cli_work/${n})
  set_tests_properties("cli: ${n}" PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "${HEWMESH_TEST_ENV}")
endforeach()
# The interrupt tests time how fast a signal is honoured (within 1 s): they run alone, not beside another
# test competing for the same cores.
set_tests_properties("cli: test_interrupts" "cli: test_run_interrupt" PROPERTIES RUN_SERIAL TRUE)
# Python tests: each tests/python/test_*.py under pytest with the module from build/python, compared with
# the hewmesh command ($HEWMESH_BIN); skipped (77) when the module is not built or pytest is missing.
file(GLOB HEWMESH_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
# In a sanitised build (HEWMESH_SANITIZE) the module needs the ASan runtime loaded first in an
# uninstrumented Python, and libstdc++ loaded with it: ASan binds its __cxa_throw interceptor when it
# starts, and Python (a C program) has no libstdc++ then, so the module's first C++ exception would
# stop the process with "CHECK failed: real___cxa_throw != 0". Python's own allocations at exit are not
# ours to check for leaks.
set(HEWMESH_PYTHON_SANITIZE_ENV "")
if(HEWMESH_SANITIZE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                  OUTPUT_VARIABLE HEWMESH_LIBASAN OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so
                  OUTPUT_VARIABLE HEWMESH_LIBSTDCXX OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(HEWMESH_PYTHON_SANITIZE_ENV
      ";LD_PRELOAD=${HEWMESH_LIBASAN}:${HEWMESH_LIBSTDCXX};ASAN_OPTIONS=halt_on_error=1:detect_leaks=0")
endif()
foreach(t IN LISTS HEWMESH_PYTHON_TESTS)
  get_filename_component(n ${t} NAME_WE)
  if(TARGET _hewmesh)
    add_test(NAME "python: ${n}" COMMAND ${HEWMESH_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/python/pytest_or_skip.py ${t}
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python)
    set_tests_properties("python: ${n}" PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT
      "${HEWMESH_TEST_ENV};PYTHONPATH=${PROJECT_BINARY_DIR}/python;HEWMESH_BIN=$<TARGET_FILE:hewmesh>${HEWMESH_PYTHON_SANITIZE_ENV}")
  else()
    add_test(NAME "python: ${n}" COMMAND sh -c "echo 'skipped: the hewmesh Python module is not built'; exit 77")
    set_tests_properties("python: ${n}" PROPERTIES SKIP_RETURN_CODE 77)
  endif()
endforeach()

# The longest tests start first (ctest orders by COST where it has no timings of its own yet, as on a
# fresh CI machine), so that none of them is left running alone at the end of a -j2 run.
set_tests_properties("cli: test_determinism" PROPERTIES COST 90)
set_tests_properties("cli: test_determinism_gpu" "cli: test_bad_inputs" "cli: test_segment_head"
                     "python: test_cli_equal" PROPERTIES COST 25)

# The engine's folder order is enforced at configure time; this shows the check refuses what it must.
add_test(NAME "build: engine layering" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/build/test_engine_layers.sh
         ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/build_work/layers)
# Nothing in the pipeline library includes a header of the tools or the viewer above it.
add_test(NAME "build: pipeline includes" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/build/test_pipeline_includes.sh
         ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/build_work/pipeline_includes)

if(HEWMESH_FUZZ AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()

if(HEWMESH_BUILD_VIEWER)
  add_subdirectory(viewer)
endif()
