// flow_arrays: the GHO flow's arrays in the layout of the float kernels (shaders/flow/*.comp), built once
// per flow and shared by the two implementations of those kernels: the Vulkan driver
// (host/kernels/flow_gpu.cpp, which uploads them) and the float CPU path (gho_flow_float.h, which runs the
// same passes on the CPU's cores). Vertices are renumbered (batch_order): array vertex n is mesh vertex
// order[n], mesh vertex i is array vertex rank[i]; positions are in the flow frame (mean edge length 1).
// The per-step volume sums (slot_sums) are taken in double from the float positions, exactly as on the
// device's host side.
#pragma once
#include <hewmesh/flow/gho_flow.h>
#include <hewmesh/flow/surface_topology.h>
#include <hewmesh/surface_mesh.h>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <vector>

namespace hewmesh::flow {

struct FlowArrays {
  std::vector<uint32_t> order, rank;
  std::vector<std::array<float, 4>> pos;    // flow frame, w = 0
  std::vector<uint32_t> tri;                // 3 per face, array vertex numbers
  // Packed CSR (flow_vertex_geometry's Topo): vf_offset at 0 (nv + 1 entries), then from the bases:
  // base[0] vf_corner (flat corner 3f + c), base[1] vv_offset (nv + 1), base[2] vv_neighbor, base[3] per
  // corner the other two vertices (j, k) of its triangle in cyclic order.
  std::vector<uint32_t> topo;
  std::array<uint32_t, 4> base{};
  std::vector<std::array<float, 2>> info;   // χ, free (1 or 0)
  std::vector<float> face_chi;              // χ_T, the mean of its vertices' χ
  // Volume sums: slots are the materials of `target` (in key order), then the interface patches.
  std::vector<uint16_t> materials;
  std::map<uint16_t, double> target;        // per material, in flow units
  uint32_t n_slots = 0;
  std::vector<std::array<uint32_t, 2>> face_slot;  // inside (+) and outside (−) material slot, ~0u none
  std::vector<uint32_t> vertex_slot;        // patch slot of a free vertex, ~0u for fixed ones
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // of the bounding box (volumes about it)
};

// sort_chunk: within each run of that many vertices the fixed ones first, then by valence (stable; 0 keeps
// the mesh's order). target: per-material volumes in mesh units.
FlowArrays build_flow_arrays(const SurfaceMesh& mesh, const SurfaceTopology& topo, const std::vector<double>& chi,
                             const FlowFrame& frame, const std::map<uint16_t, double>& target, uint32_t sort_chunk);

// Sets a.target from per-material volumes in mesh units (mm³), the materials build_flow_arrays was given
// (flow_volume_target keeps them), so the slots stay as they are.
void set_flow_target(FlowArrays& a, const FlowFrame& frame, const std::map<uint16_t, double>& target);

// Per slot: the signed volumes of the faces about `centre` (+ inside, − outside) and then, for the patch
// slots, the masses geo[i][3] of their free vertices; in double.
std::vector<double> slot_sums(const FlowArrays& a, const std::vector<std::array<float, 4>>& pos,
                              const std::vector<std::array<float, 4>>& geo);

// The per-slot offsets of one volume correction (materials' slots 0; volume_offsets on slot_sums) and the
// largest relative drift before it.
std::vector<float> flow_volume_offsets(const FlowArrays& a, const std::vector<double>& sums, double& worst,
                                       const std::vector<std::array<uint16_t, 2>>& patch_pairs);

// Writes the free vertices' final positions back into the mesh (mesh frame).
void write_back_positions(const FlowArrays& a, const SurfaceTopology& topo, const FlowFrame& frame,
                          const std::vector<std::array<float, 4>>& pos, SurfaceMesh& mesh);

}  // namespace hewmesh::flow
