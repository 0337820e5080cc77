#version 450
#extension GL_GOOGLE_include_directive : require
// GHO flow, pass 3 (CPU reference: gho_vertex_velocity): one invocation per vertex gathers
// □H_i = −(1/M_i) Σ_T ∇φ_i · q_T over its triangles, adds the tangential pull τ χ_i P_i (c_i − x_i)
// towards its neighbours' nb_mean (CSR vv_offset/vv_neighbor) and writes x_i + dt · v_i to `out`.
// Fixed (feature) vertices are copied unchanged.
#include "flow_common.glsl"

layout(local_size_x_id = 0) in;
layout(std430, set = 0, binding = 0) readonly buffer Pos { vec4 pos[]; };
layout(std430, set = 0, binding = 1) readonly buffer Tri { uint tri[]; };
// Packed CSR: vf_offset at 0, vf_corner, vv_offset and vv_neighbor from the push-constant bases.
layout(std430, set = 0, binding = 2) readonly buffer Topo { uint topo[]; };
layout(std430, set = 0, binding = 3) readonly buffer Geo { vec4 geo[]; };
layout(std430, set = 0, binding = 4) readonly buffer Flux { vec4 flux[]; };
layout(std430, set = 0, binding = 5) readonly buffer Info { vec2 info[]; };  // χ, free (1 or 0)
layout(std430, set = 0, binding = 6) writeonly buffer Out { vec4 out_pos[]; };
layout(push_constant) uniform Push {
  uint n_vertices;
  float dt;
  float tangential;
  uint vf_corner;
  uint vv_offset;
  uint vv_neighbor;
} pc;

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= pc.n_vertices) return;
  const vec4 xi = pos[i];
  const vec4 g = geo[i];
  const vec2 inf = info[i];
  if (inf.y == 0.0 || g.w <= 1e-30) {
    out_pos[i] = xi;
    return;
  }
  float box = 0.0;
  for (uint k = topo[i]; k < topo[i + 1u]; ++k) {
    const uint fc = topo[pc.vf_corner + k];
    const uint f = fc / 3u, c = fc % 3u;
    const FaceGradients fg = face_gradients(pos[tri[3u * f]].xyz, pos[tri[3u * f + 1u]].xyz, pos[tri[3u * f + 2u]].xyz);
    const vec3 gi = c == 0u ? fg.g0 : (c == 1u ? fg.g1 : fg.g2);
    box -= dot(gi, flux[f].xyz);
  }
  box /= g.w;
  vec3 nb_mean = vec3(0.0);
  const uint b = topo[pc.vv_offset + i], e = topo[pc.vv_offset + i + 1u];
  for (uint k = b; k < e; ++k) nb_mean += pos[topo[pc.vv_neighbor + k]].xyz;
  nb_mean /= float(e - b);
  const vec3 n = g.xyz;
  vec3 d = nb_mean - xi.xyz;
  d -= n * dot(n, d);
  out_pos[i] = vec4(xi.xyz + pc.dt * (box * n + pc.tangential * inf.x * d), xi.w);
}
