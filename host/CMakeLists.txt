# hewmesh::host: the only code that talks to Vulkan. A thin RAII layer (src/) and the GPU driver of each
# data-parallel engine kernel (kernels/), with the same params and results as its CPU reference.
file(GLOB_RECURSE HEWMESH_HOST_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/kernels/*.cpp)
add_library(hewmesh_host STATIC ${HEWMESH_HOST_SOURCES})
add_library(hewmesh::host ALIAS hewmesh_host)
target_include_directories(hewmesh_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hewmesh_host PUBLIC hewmesh::engine Vulkan::Vulkan PRIVATE hewmesh::shaders fmt::fmt)
hewmesh_warnings(hewmesh_host)
