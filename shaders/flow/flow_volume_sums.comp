#version 450
#extension GL_GOOGLE_include_directive : require
// GHO flow, volume correction inputs (CPU reference: material_volumes and the patch masses in
// correct_volumes, engine/flow/volume_correction.cpp). Two parts in one dispatch over max(F, V) items:
//  - faces: the signed volume of (centre, a, b, c) goes + to the slot of the inside material and − to the
//    outside one (slot ~0u: background, no sum);
//  - vertices: the mass M_i of a free vertex goes to its patch's slot (after the material slots).
// Each invocation sums kItems items in registers; each workgroup writes its partial sums to partial[group · n_slots + slot]; the host adds them in double.
// The workgroup size must be a power of two and at least kSlots.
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
  uint slot_base;    // this dispatch sums slots slot_base .. slot_base + kSlots − 1 (the host repeats it)
} pc;

const uint kSlots = 16;
shared float sums[gl_WorkGroupSize.x * kSlots];

const uint kItems = 32;  // items per invocation: registers first, one shared-memory reduction per workgroup

void main() {
  const uint l = gl_LocalInvocationID.x;
  float acc[kSlots];
  for (uint k = 0u; k < kSlots; ++k) acc[k] = 0.0;
  const uint first = gl_WorkGroupID.x * gl_WorkGroupSize.x * kItems + l;
  for (uint it = 0u; it < kItems; ++it) {
    const uint id = first + it * gl_WorkGroupSize.x;
    if (id < pc.n_faces) {
      const vec3 a = pos[tri[3u * id]].xyz - pc.centre.xyz, b = pos[tri[3u * id + 1u]].xyz - pc.centre.xyz,
                 c = pos[tri[3u * id + 2u]].xyz - pc.centre.xyz;
      const float vol = dot(a, cross(b, c)) / 6.0;
      const uvec2 fs = face_slot[id];
      if (fs.x >= pc.slot_base && fs.x < pc.slot_base + kSlots) acc[fs.x - pc.slot_base] += vol;
      if (fs.y >= pc.slot_base && fs.y < pc.slot_base + kSlots) acc[fs.y - pc.slot_base] -= vol;
    }
    if (id < pc.n_vertices) {
      const uint vs = vertex_slot[id];
      if (vs >= pc.slot_base && vs < pc.slot_base + kSlots) acc[vs - pc.slot_base] += geo[id].w;
    }
  }
  for (uint k = 0u; k < kSlots; ++k) sums[l * kSlots + k] = acc[k];
  barrier();
  for (uint h = gl_WorkGroupSize.x / 2u; h > 0u; h >>= 1u) {
    if (l < h)
      for (uint k = 0u; k < kSlots; ++k) sums[l * kSlots + k] += sums[(l + h) * kSlots + k];
    barrier();
  }
  if (l < kSlots && pc.slot_base + l < pc.n_slots) partial[gl_WorkGroupID.x * pc.n_slots + pc.slot_base + l] = sums[l];
}
