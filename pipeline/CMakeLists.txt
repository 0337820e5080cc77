# hewmesh::pipeline: the pipeline as a library above host (engine <- host <- pipeline <- tools, viewer,
# python): the stage order, the hex stage beside the tet stages, the device policy, the report files.
# It prints nothing and holds no globals; callers inject progress, cancellation, live views and the
# picture renderer (include/hewmesh/pipeline/run_pipeline.h: PipelineHooks).
file(GLOB HEWMESH_PIPELINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(hewmesh_pipeline STATIC ${HEWMESH_PIPELINE_SOURCES})
add_library(hewmesh::pipeline ALIAS hewmesh_pipeline)
target_include_directories(hewmesh_pipeline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hewmesh_pipeline
  PUBLIC hewmesh::host hewmesh::engine nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt ZLIB::ZLIB)
hewmesh_warnings(hewmesh_pipeline)
# The MPI communicator (src/mpi_world.cpp) only under HEWMESH_MPI; the single-process one always.
if(HEWMESH_MPI)
  target_link_libraries(hewmesh_pipeline PRIVATE MPI::MPI_C)
  target_compile_definitions(hewmesh_pipeline PRIVATE HEWMESH_MPI=1)
endif()
# The arrows point one way: nothing here includes a header of the tools or the viewer above it.
include(CheckPipelineIncludes)
hewmesh_check_pipeline_includes(${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR})
