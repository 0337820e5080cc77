// The per-vertex step-size bound of the GHO flow (CPU reference: gho_vertex_rate in
// engine/flow/gho_kernels.cpp), shared by flow_rate.comp and flow_update.comp: ra_i = Σ_T rate_c / M_i (the
// face pass's Gershgorin row terms, faceq[corner_rate + 3f + c]) times the largest x → H row bound rl_j over i and its
// edge neighbours (for a free vertex, whose triangles form one closed fan, exactly the vertices of its
// triangles). Needs the buffers Topo, Curv (y = row bound), FaceQ and Rate and the push constants
// n_vertices, vf_corner, vv_offset, vv_neighbor and corner_rate. Call for free vertices with mass > 0 only.
#ifndef HEWMESH_FLOW_RATE_COMMON_GLSL
#define HEWMESH_FLOW_RATE_COMMON_GLSL

float vertex_rate_bound(uint i, float mass) {
  float row = 0.0, rl = curv[i].y;
  for (uint k = topo[i]; k < topo[i + 1u]; ++k) {
    row += faceq[pc.corner_rate + topo[pc.vf_corner + k]];
  }
  const uint b = topo[pc.vv_offset + i], e = topo[pc.vv_offset + i + 1u];
  for (uint k = b; k < e; ++k) rl = max(rl, curv[topo[pc.vv_neighbor + k]].y);
  return row / mass * rl;
}

// Rate { uint rate[]; } holds the per-vertex bounds' float bits at 0 .. n_vertices − 1 and their maximum at
// n_vertices: each subgroup's largest r goes there by one atomicMax on the float's bits (non-negative
// floats order like their bit patterns). A subgroup reduction instead of a workgroup one in shared memory:
// on lavapipe each barrier() is a coroutine switch of every invocation, which made the reduction cost as
// much as the gathers. The shader must enable GL_KHR_shader_subgroup_arithmetic (Vulkan 1.1).
void rate_max(float r) {
  const float m = subgroupMax(r);
  if (subgroupElect() && m > 0.0) atomicMax(rate[pc.n_vertices], floatBitsToUint(m));
}

#endif
