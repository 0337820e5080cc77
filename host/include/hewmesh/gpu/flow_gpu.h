// The GHO interface flow on a Vulkan device: the same algorithm, parameters and report as
// hewmesh::smooth_surface (engine/flow/gho_flow.h). Everything per step runs as shaders/flow/*.comp over
// the CSR adjacency of SurfaceTopology, in float, in flow coordinates (mean edge length 1), on buffers
// that stay on the device for the whole flow: per sub-step the vertex pass (geometry and mean curvature),
// the face pass (shape-operator flux, per-corner □H and rate terms) and the update (with the stiff-vertex
// scaling; the first sub-step of a step also evaluates the per-vertex rate bounds and their maximum, which
// plans the next step); after the sub-steps one more vertex pass that also sums the per-material volumes
// and per-patch masses (per workgroup), and at the start of the next step the volume correction
// (flow_correct). One submission per step: the host reads one float (the rate bound) and the partial sums
// (workgroups × slots floats, added in double), solves the tiny correction system (volume_offsets) and
// uploads one offset per patch; positions are uploaded once and downloaded once. laplace and none run the
// CPU reference (nothing to gain). Agreement with the CPU reference: tests/host/test_flow_gpu.cpp.
#pragma once
#include <hewmesh/flow/gho_flow.h>
#include <hewmesh/gpu/context.h>

namespace hewmesh::gpu {

GhoFlowReport smooth_surface_gpu(Context& ctx, SurfaceMesh& mesh, const GhoFlowParams& params = {},
                                 uint32_t workgroup_size = 64);

}  // namespace hewmesh::gpu
