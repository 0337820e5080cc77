// gho_flow_float: the GHO interface flow with the device kernels' arithmetic run on the CPU's cores. The
// passes are those of shaders/flow/*.comp, line for line and in float, on the arrays the Vulkan driver
// uploads (flow_arrays.h): per sub-step the vertex pass (normals, masses, mean curvature, fan centroids),
// the face pass (shape-operator flux, per-corner □H terms; the rate terms in a step's first sub-step only)
// and the update (stiff-vertex scaling; the first sub-step evaluates the rate bounds that plan the next
// step); per step the volume sums in double and the correction along the last sub-step's normals at the
// start of the next step. Each pass is a parallel loop over independent elements, so the result does not
// depend on the thread count. Same parameters and report as smooth_surface (gho_flow.h; device
// "cpu-float"); laplace and none run smooth_surface.
//
// Why a third implementation: on a machine whose only Vulkan device is a CPU (Mesa lavapipe) the float
// kernels compiled as C++ run the same flow in a fraction of lavapipe's time and of the double
// reference's (see docs/benchmarks/devices.md); `--device auto` picks it there. The double reference
// (smooth_surface) stays the oracle; tests/engine/flow/test_gho_flow_float.cpp checks this path against it
// and the Vulkan path against this one (tests/host/test_flow_gpu.cpp).
#pragma once
#include <hewmesh/flow/gho_flow.h>

#include <cstdint>

namespace hewmesh::flow {

// sort_chunk: the vertex numbering of flow_arrays.h (the result does not depend on it beyond the double
// volume sums' order). progress as smooth_surface's.
GhoFlowReport smooth_surface_float(SurfaceMesh& mesh, const GhoFlowParams& params = {}, uint32_t sort_chunk = 1024,
                                   const Progress& progress = {});

}  // namespace hewmesh::flow
