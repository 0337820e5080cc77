// The GHO interface flow on a Vulkan device: the same algorithm, parameters and report as
// hewmesh::smooth_surface (engine/flow/gho_flow.h). The three per-step passes (vertex geometry and mean
// curvature, face shape-operator flux, □H + tangential update) run as shaders/flow/*.comp over the CSR
// adjacency of SurfaceTopology, in float, in flow coordinates (mean edge length 1). The host plans the
// sub-steps of each step (gho_substep_plan, double) and applies the per-material volume correction
// (correct_volumes) between steps, so it downloads and uploads the positions once per step; all
// sub-steps of one step are one submission. laplace and none run the CPU reference (nothing to gain).
// Agreement with the CPU reference: see tests/host/test_flow_gpu.cpp.
#pragma once
#include <hewmesh/flow/gho_flow.h>
#include <hewmesh/gpu/context.h>

namespace hewmesh::gpu {

GhoFlowReport smooth_surface_gpu(Context& ctx, SurfaceMesh& mesh, const GhoFlowParams& params = {},
                                 uint32_t workgroup_size = 64);

}  // namespace hewmesh::gpu
