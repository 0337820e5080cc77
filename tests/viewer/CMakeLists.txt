# hewmesh-view tests (built when HEWMESH_BUILD_VIEWER is ON): offscreen rendering on the Vulkan device
# (lavapipe in CI) with validation on, the command's error handling, and window mode under Xvfb.
file(GLOB HEWMESH_VIEW_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(test_viewer ${HEWMESH_VIEW_TESTS})
target_link_libraries(test_viewer PRIVATE hewmesh_test_main hewmesh::view hewmesh::engine PkgConfig::STB fmt::fmt)
target_compile_definitions(test_viewer PRIVATE HEWMESH_VIEW_EXE="$<TARGET_FILE:hewmesh-view>")
add_dependencies(test_viewer hewmesh-view)
hewmesh_warnings(test_viewer)
catch_discover_tests(test_viewer EXTRA_ARGS -w NoTests TEST_PREFIX "viewer: " TEST_SPEC "~[window]"
  PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "${HEWMESH_CATCH_TEST_ENV}")

# Window tests need an X server: run them under xvfb-run (Debian xvfb, xauth); skipped without it.
find_program(XVFB_RUN xvfb-run)
if(XVFB_RUN)
  add_test(NAME "viewer: window mode under Xvfb"
           COMMAND ${XVFB_RUN} -a -s "-screen 0 1280x1024x24 -noreset" $<TARGET_FILE:test_viewer> "[window]")
else()
  add_test(NAME "viewer: window mode under Xvfb" COMMAND sh -c "echo 'xvfb-run not found (apt-get install xvfb xauth)'; exit 77")
endif()
set_tests_properties("viewer: window mode under Xvfb" PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "${HEWMESH_TEST_ENV}"
                     TIMEOUT 300)
