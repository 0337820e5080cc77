// The GHO interface flow on a Vulkan device: the same algorithm, parameters and report as
// hewmesh::smooth_surface (engine/flow/gho_flow.h). Everything per step runs as shaders/flow/*.comp over
// the CSR adjacency of SurfaceTopology, in float, in flow coordinates (mean edge length 1), on buffers
// that stay on the device for the whole flow: per sub-step the vertex pass (geometry and mean curvature),
// the face pass (shape-operator flux, per-corner □H and rate terms) and the update (with the stiff-vertex
// scaling; the first sub-step of a step also evaluates the per-vertex rate bounds and their maximum, which
// plans the next step); the volume correction (flow_correct, at the start of the next step) moves along
// the normals of the last sub-step's vertex pass, as correct_volumes with given geometry does. One submission
// per step: the host reads one float (the rate bound), the positions and the vertex pass, sums the
// per-material volumes and per-patch masses in double (on lavapipe far cheaper than a device reduction
// into per-slot sums), solves the tiny correction system (volume_offsets) and uploads one offset per
// patch. Positions are uploaded once; laplace and none run the
// CPU reference (nothing to gain). Agreement with the CPU reference: tests/host/test_flow_gpu.cpp.
#pragma once
#include <hewmesh/flow/gho_flow.h>
#include <hewmesh/gpu/context.h>

namespace hewmesh::gpu {

// sort_chunk: the device numbers the vertices so that within each run of that many the fixed ones come
// first and the rest by valence (equal work per SIMD batch; 0 keeps the mesh's order). Results do not
// depend on it beyond the host's double sums.
// progress as flow::smooth_surface's (reported and checked between the per-step submissions).
flow::GhoFlowReport smooth_surface_gpu(Context& ctx, SurfaceMesh& mesh, const flow::GhoFlowParams& params = {},
                                       uint32_t workgroup_size = 64, uint32_t sort_chunk = 1024,
                                       const Progress& progress = {});

}  // namespace hewmesh::gpu
