#version 450
#extension GL_GOOGLE_include_directive : require
// GHO flow, volume correction (CPU reference: the last loop of correct_volumes): every free vertex moves
// along its normal by the offset of its interface patch, x_i += s_P n_i, in place.
#include "flow_common.glsl"

layout(local_size_x_id = 0) in;
layout(std430, set = 0, binding = 0) buffer Pos { vec4 pos[]; };
layout(std430, set = 0, binding = 1) readonly buffer Geo { vec4 geo[]; };
layout(std430, set = 0, binding = 2) readonly buffer VertexSlot { uint vertex_slot[]; };  // patch slot or ~0u
layout(std430, set = 0, binding = 3) readonly buffer Offset { float offset[]; };  // per slot (materials first)
layout(push_constant) uniform Push { uint n_vertices; } pc;

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= pc.n_vertices) return;
  const uint s = vertex_slot[i];
  if (s == ~0u) return;
  pos[i].xyz += offset[s] * geo[i].xyz;
}
