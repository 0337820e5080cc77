#version 450
#extension GL_GOOGLE_include_directive : require
// GHO flow, pass 1 (CPU reference: gho_vertex_geometry in engine/flow/gho_kernels.cpp). One invocation
// per vertex gathers its incident triangles (CSR vf_offset, and per corner the other two vertices (j, k)
// in the face's cyclic order from pc.vf_jk, so no triangle lookup): the volume gradient g_i (normal
// n_i = g/|g|, mass |g|), the cotan mean curvature H_i and the Gershgorin row bound of x → H,
// Σ(|cot|)/(2 M_i), and the centroid of its fan's vertices.
#include "flow_common.glsl"

layout(local_size_x_id = 0) in;
layout(std430, set = 0, binding = 0) readonly buffer Pos { vec4 pos[]; };
// Packed CSR: vf_offset at 0 (n_vertices + 1 entries), vf_corner from pc.vf_corner, 2 per corner at pc.vf_jk.
layout(std430, set = 0, binding = 1) readonly buffer Topo { uint topo[]; };
layout(std430, set = 0, binding = 2) writeonly buffer Geo { vec4 geo[]; };  // n, mass
layout(std430, set = 0, binding = 3) writeonly buffer Curv { vec2 curv[]; };  // H, row bound
// The mean of the corners' first other vertices j: for a free vertex (one closed fan) its edge neighbours'
// centroid, which flow_update's tangential term needs (so the update gathers no positions).
layout(std430, set = 0, binding = 4) writeonly buffer FanMean { vec4 fan_mean[]; };
layout(push_constant) uniform Push {
  uint n_vertices;
  uint vf_corner;
  uint vf_jk;
} pc;

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= pc.n_vertices) return;
  const vec3 xi = pos[i].xyz;
  vec3 grad = vec3(0.0), lap = vec3(0.0), sum_j = vec3(0.0);
  float cot_abs = 0.0;
  for (uint k = topo[i]; k < topo[i + 1u]; ++k) {
    const vec3 xj = pos[topo[pc.vf_jk + 2u * k]].xyz;
    const vec3 xk = pos[topo[pc.vf_jk + 2u * k + 1u]].xyz;
    sum_j += xj;
    // Both corner angles' |sin|·lengths equal the triangle's doubled area |c|: one cross per corner.
    const vec3 c = cross(xj - xi, xk - xi);
    grad += c / 6.0;
    const float s = length(c);
    const float cot_j = corner_cot(dot(xi - xj, xk - xj), s);
    const float cot_k = corner_cot(dot(xi - xk, xj - xk), s);
    lap += cot_k * (xi - xj) + cot_j * (xi - xk);
    cot_abs += abs(cot_j) + abs(cot_k);
  }
  const float mass = length(grad);
  vec3 n = vec3(0.0);
  float h = 0.0, rl = 0.0;
  if (mass > 1e-30) {
    n = grad / mass;
    h = dot(n, lap) / (4.0 * mass);
    rl = cot_abs / (2.0 * mass);
  }
  geo[i] = vec4(n, mass);
  curv[i] = vec2(h, rl);
  const uint corners = topo[i + 1u] - topo[i];
  fan_mean[i] = vec4(corners > 0u ? sum_j / float(corners) : xi, 0.0);
}
