#version 450
#extension GL_GOOGLE_include_directive : require
// GHO flow, step-size bound (CPU reference: gho_vertex_rate in engine/flow/gho_kernels.cpp). One
// invocation per vertex (written to vertex_rate): ra_i = Σ_T rate_c / M_i (the face pass's Gershgorin row terms) times the
// largest x → H row bound rl_j over i and the vertices of its triangles; free vertices only. The
// workgroup's maximum goes to rate[0] by atomicMax on the float's bits (non-negative floats order like
// their bit patterns).
#include "flow_common.glsl"

layout(local_size_x_id = 0) in;
layout(std430, set = 0, binding = 0) readonly buffer Tri { uint tri[]; };
layout(std430, set = 0, binding = 1) readonly buffer Topo { uint topo[]; };
layout(std430, set = 0, binding = 2) readonly buffer Geo { vec4 geo[]; };
layout(std430, set = 0, binding = 3) readonly buffer Curv { vec2 curv[]; };
layout(std430, set = 0, binding = 4) readonly buffer FaceQ { vec4 faceq[]; };
layout(std430, set = 0, binding = 5) readonly buffer Info { vec2 info[]; };  // χ, free
layout(std430, set = 0, binding = 6) buffer Rate { uint rate[]; };
layout(std430, set = 0, binding = 7) writeonly buffer VertexRate { float vertex_rate[]; };
layout(push_constant) uniform Push {
  uint n_vertices;
  uint vf_corner;
} pc;

shared float partial[gl_WorkGroupSize.x];

void main() {
  const uint i = gl_GlobalInvocationID.x, l = gl_LocalInvocationID.x;
  float r = 0.0;
  if (i < pc.n_vertices && info[i].y != 0.0 && geo[i].w > 1e-30) {
    float row = 0.0, rl = curv[i].y;
    for (uint k = topo[i]; k < topo[i + 1u]; ++k) {
      const uint fc = topo[pc.vf_corner + k];
      const uint f = fc / 3u;
      row += faceq[2u * f + 1u][fc % 3u];
      rl = max(rl, max(curv[tri[3u * f]].y, max(curv[tri[3u * f + 1u]].y, curv[tri[3u * f + 2u]].y)));
    }
    r = row / geo[i].w * rl;
  }
  if (i < pc.n_vertices) vertex_rate[i] = r;
  partial[l] = r;
  barrier();
  for (uint s = gl_WorkGroupSize.x / 2u; s > 0u; s >>= 1u) {
    if (l < s) partial[l] = max(partial[l], partial[l + s]);
    barrier();
  }
  if (l == 0u && partial[0] > 0.0) atomicMax(rate[0], floatBitsToUint(partial[0]));
}
