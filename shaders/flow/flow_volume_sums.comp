#version 450
#extension GL_GOOGLE_include_directive : require
// GHO flow, volume correction inputs (CPU reference: material_volumes and the patch masses in
// correct_volumes, engine/flow/volume_correction.cpp). Two parts in one dispatch over max(F, V) items:
//  - faces: the signed volume of (centre, a, b, c) goes + to the slot of the inside material and − to the
//    outside one (slot ~0u: background, no sum);
//  - vertices: the mass M_i of a free vertex goes to its patch's slot (after the material slots).
// Each workgroup writes its partial sums to partial[group · n_slots + slot]; the host adds them in double.
// The workgroup size must be a power of two.
#include "flow_common.glsl"

layout(local_size_x_id = 0) in;
layout(std430, set = 0, binding = 0) readonly buffer Pos { vec4 pos[]; };
layout(std430, set = 0, binding = 1) readonly buffer Tri { uint tri[]; };
layout(std430, set = 0, binding = 2) readonly buffer FaceSlot { uvec2 face_slot[]; };  // inside, outside
layout(std430, set = 0, binding = 3) readonly buffer Geo { vec4 geo[]; };
layout(std430, set = 0, binding = 4) readonly buffer VertexSlot { uint vertex_slot[]; };  // patch slot or ~0u
layout(std430, set = 0, binding = 5) writeonly buffer Partial { float partial[]; };
layout(push_constant) uniform Push {
  uint n_faces;
  uint n_vertices;
  uint n_materials;  // slots 0 .. n_materials − 1
  uint n_slots;      // materials, then patches
  vec4 centre;
} pc;

shared float sums[gl_WorkGroupSize.x];

float reduce(float v) {
  const uint l = gl_LocalInvocationID.x;
  sums[l] = v;
  barrier();
  for (uint s = gl_WorkGroupSize.x / 2u; s > 0u; s >>= 1u) {
    if (l < s) sums[l] += sums[l + s];
    barrier();
  }
  const float total = sums[0];
  barrier();
  return total;
}

void main() {
  const uint id = gl_GlobalInvocationID.x;
  float vol = 0.0;
  uvec2 fs = uvec2(~0u);
  if (id < pc.n_faces) {
    const vec3 a = pos[tri[3u * id]].xyz - pc.centre.xyz, b = pos[tri[3u * id + 1u]].xyz - pc.centre.xyz,
               c = pos[tri[3u * id + 2u]].xyz - pc.centre.xyz;
    vol = dot(a, cross(b, c)) / 6.0;
    fs = face_slot[id];
  }
  float mass = 0.0;
  uint vs = ~0u;
  if (id < pc.n_vertices) {
    vs = vertex_slot[id];
    mass = geo[id].w;
  }
  const uint base = gl_WorkGroupID.x * pc.n_slots;
  for (uint s = 0u; s < pc.n_materials; ++s) {
    const float t = reduce((fs.x == s ? vol : 0.0) - (fs.y == s ? vol : 0.0));
    if (gl_LocalInvocationID.x == 0u) partial[base + s] = t;
  }
  for (uint s = pc.n_materials; s < pc.n_slots; ++s) {
    const float t = reduce(vs == s ? mass : 0.0);
    if (gl_LocalInvocationID.x == 0u) partial[base + s] = t;
  }
}
