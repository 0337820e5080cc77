#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_arithmetic : require
// GHO flow, pass 3 (CPU reference: gho_vertex_velocity): one invocation per vertex gathers
// □H_i = −(1/M_i) Σ_T ∇φ_i · q_T over its triangles (the face pass's per-corner ∇φ_c · q_T), adds the
// tangential pull τ χ_i P_i (c_i − x_i) towards its neighbours' centroid (from flow_vertex_geometry) and
// writes x_i + dt · v_i to `out` (dt scaled down for stiff vertices, see stiff_scale in gho_flow.h).
// In the first sub-step of a step (pc.first = 1) the vertex's rate bound is evaluated here
// (flow_rate_common.glsl), its float bits written to rate[i] for the later sub-steps, and the maximum goes
// to rate[n_vertices] for the next step's plan; later sub-steps read rate[i]. Fixed (feature) vertices are copied unchanged.
#include "flow_common.glsl"

layout(local_size_x_id = 0) in;
layout(std430, set = 0, binding = 0) readonly buffer Pos { vec4 pos[]; };
// Packed CSR: vf_offset at 0, vf_corner, vv_offset and vv_neighbor from the push-constant bases.
layout(std430, set = 0, binding = 1) readonly buffer Topo { uint topo[]; };
layout(std430, set = 0, binding = 2) readonly buffer Geo { vec4 geo[]; };
layout(std430, set = 0, binding = 3) readonly buffer Curv { vec2 curv[]; };  // H, row bound
layout(std430, set = 0, binding = 4) readonly buffer FaceQ { float faceq[]; };  // flow_face_flux: 3F box terms, 3F rate terms
layout(std430, set = 0, binding = 5) readonly buffer Info { vec2 info[]; };  // χ, free (1 or 0)
layout(std430, set = 0, binding = 6) writeonly buffer Out { vec4 out_pos[]; };
layout(std430, set = 0, binding = 7) buffer Rate { uint rate[]; };  // per vertex (float bits), then the maximum
layout(std430, set = 0, binding = 8) readonly buffer FanMean { vec4 fan_mean[]; };  // flow_vertex_geometry
layout(push_constant) uniform Push {
  uint n_vertices;
  float dt;
  float tangential;
  uint vf_corner;
  uint vv_offset;
  uint vv_neighbor;
  float rate_cap;  // > 0: a vertex with a larger rate bound moves with dt · rate_cap / rate (stiff_scale)
  uint first;      // 1: evaluate the rate bounds (first sub-step of a step)
  uint corner_rate;  // 3 · n_faces
  uint vf_jk;        // per corner the other two vertices (j, k) of its triangle
} pc;

#include "flow_rate_common.glsl"

void main() {
  const uint i = gl_GlobalInvocationID.x;
  const bool first = pc.first != 0u;
  float rate_i = 0.0;
  if (i < pc.n_vertices) {
    const vec4 xi = pos[i];
    const vec4 g = geo[i];
    const vec2 inf = info[i];
    if (inf.y == 0.0 || g.w <= 1e-30) {
      out_pos[i] = xi;
      if (first) rate[i] = 0u;
    } else {
      // One loop over the fan's corners. A free vertex's triangles form one closed fan, so the first
      // other vertex j of its corners runs over its edge neighbours once each (the vv CSR's set): the
      // vertex pass stored their centroid, and the rate bound's star maximum reads them from the (j, k) table.
      float box = 0.0, row = 0.0, rl = curv[i].y;
      const uint b = topo[i], e = topo[i + 1u];
      if (first) {
        for (uint k = b; k < e; ++k) {
          const uint c = topo[pc.vf_corner + k];
          box -= faceq[c];
          row += faceq[pc.corner_rate + c];
          rl = max(rl, curv[topo[pc.vf_jk + 2u * k]].y);
        }
      } else {
        for (uint k = b; k < e; ++k) box -= faceq[topo[pc.vf_corner + k]];
      }
      box /= g.w;
      const vec3 n = g.xyz;
      vec3 d = fan_mean[i].xyz - xi.xyz;
      d -= n * dot(n, d);
      if (first) {
        rate_i = row / g.w * rl;  // vertex_rate_bound (flow_rate_common.glsl), fused into the loop above
        rate[i] = floatBitsToUint(rate_i);
      } else {
        rate_i = uintBitsToFloat(rate[i]);
      }
      const float h = pc.rate_cap > 0.0 && rate_i > pc.rate_cap ? pc.dt * (pc.rate_cap / rate_i) : pc.dt;
      out_pos[i] = vec4(xi.xyz + h * (box * n + pc.tangential * inf.x * d), xi.w);
    }
  }
  if (first) rate_max(rate_i);  // uniform branch: the whole dispatch takes it
}
