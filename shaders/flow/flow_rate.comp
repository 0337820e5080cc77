#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_arithmetic : require
// GHO flow, step-size bound before the first step (CPU reference: gho_vertex_rate in
// engine/flow/gho_kernels.cpp; afterwards flow_update evaluates it in its first sub-step). One invocation
// per vertex writes its bound's bits to rate[i] (0 for fixed vertices) and the maximum goes to
// rate[n_vertices] (flow_rate_common.glsl).

layout(local_size_x_id = 0) in;
layout(std430, set = 0, binding = 0) readonly buffer Topo { uint topo[]; };
layout(std430, set = 0, binding = 1) readonly buffer Geo { vec4 geo[]; };
layout(std430, set = 0, binding = 2) readonly buffer Curv { vec2 curv[]; };
layout(std430, set = 0, binding = 3) readonly buffer FaceQ { float faceq[]; };  // flow_face_flux
layout(std430, set = 0, binding = 4) readonly buffer Info { vec2 info[]; };  // χ, free
layout(std430, set = 0, binding = 5) buffer Rate { uint rate[]; };  // per vertex, then the maximum
layout(push_constant) uniform Push {
  uint n_vertices;
  uint vf_corner;
  uint vv_offset;
  uint vv_neighbor;
  uint corner_rate;  // 3 · n_faces
} pc;

#include "flow_rate_common.glsl"

void main() {
  const uint i = gl_GlobalInvocationID.x;
  float r = 0.0;
  if (i < pc.n_vertices && info[i].y != 0.0 && geo[i].w > 1e-30) r = vertex_rate_bound(i, geo[i].w);
  if (i < pc.n_vertices) rate[i] = floatBitsToUint(r);
  rate_max(r);
}
