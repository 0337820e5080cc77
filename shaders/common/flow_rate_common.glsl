// The per-vertex step-size bound of the GHO flow (CPU reference: gho_vertex_rate in
// engine/flow/gho_kernels.cpp), shared by flow_rate.comp and flow_update.comp: ra_i = Σ_T rate_c / M_i (the
// face pass's Gershgorin row terms, faceq[2f + 1]) times the largest x → H row bound rl_j over i and its
// edge neighbours (for a free vertex, whose triangles form one closed fan, exactly the vertices of its
// triangles). Needs the buffers Topo, Curv (y = row bound), FaceQ and Rate and the push constants
// n_vertices, vf_corner, vv_offset and vv_neighbor. Call for free vertices with mass > 0 only.
#ifndef HEWMESH_FLOW_RATE_COMMON_GLSL
#define HEWMESH_FLOW_RATE_COMMON_GLSL

float vertex_rate_bound(uint i, float mass) {
  float row = 0.0, rl = curv[i].y;
  for (uint k = topo[i]; k < topo[i + 1u]; ++k) {
    const uint fc = topo[pc.vf_corner + k];
    row += faceq[2u * (fc / 3u) + 1u][fc % 3u];
  }
  const uint b = topo[pc.vv_offset + i], e = topo[pc.vv_offset + i + 1u];
  for (uint k = b; k < e; ++k) rl = max(rl, curv[topo[pc.vv_neighbor + k]].y);
  return row / mass * rl;
}

// Rate { uint rate[]; } holds the per-vertex bounds' float bits at 0 .. n_vertices − 1 and their maximum at
// n_vertices: the largest r over the workgroup goes there by atomicMax on the float's bits (non-negative
// floats order like their bit patterns). Every invocation of the workgroup must call it.
shared float rate_partial[gl_WorkGroupSize.x];
void workgroup_rate_max(float r) {
  const uint l = gl_LocalInvocationID.x;
  rate_partial[l] = r;
  barrier();
  for (uint s = gl_WorkGroupSize.x / 2u; s > 0u; s >>= 1u) {
    if (l < s) rate_partial[l] = max(rate_partial[l], rate_partial[l + s]);
    barrier();
  }
  if (l == 0u && rate_partial[0] > 0.0) atomicMax(rate[pc.n_vertices], floatBitsToUint(rate_partial[0]));
}

#endif
