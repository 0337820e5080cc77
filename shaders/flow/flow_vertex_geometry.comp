#version 450
#extension GL_GOOGLE_include_directive : require
// GHO flow, pass 1 (CPU reference: gho_vertex_geometry in engine/flow/gho_kernels.cpp). One invocation
// per vertex gathers its incident triangles (CSR vf_offset, and per corner the other two vertices (j, k)
// in the face's cyclic order from pc.vf_jk, so no triangle lookup): the volume gradient g_i (normal
// n_i = g/|g|, mass |g|), the cotan mean curvature H_i and the Gershgorin row bound of x → H,
// Σ(|cot|)/(2 M_i).
// With pc.sums = 1 the same dispatch also yields the volume-correction inputs (CPU reference:
// material_volumes and the patch masses in correct_volumes): each corner adds a third of its face's
// signed volume about pc.centre to the slot of the face's inside material and subtracts it from the
// outside one (slot ~0u: background, no sum), and a free vertex adds its mass M_i to its patch's slot
// (after the material slots). Each workgroup writes its sums of slots slot_base .. slot_base + kSlots − 1
// to partial[group · n_slots + slot]; the host adds them in double (and repeats the dispatch when there are
// more than kSlots slots). The workgroup size must be a power of two and at least kSlots.
#include "flow_common.glsl"

layout(local_size_x_id = 0) in;
layout(std430, set = 0, binding = 0) readonly buffer Pos { vec4 pos[]; };
// Packed CSR: vf_offset at 0 (n_vertices + 1 entries), vf_corner from pc.vf_corner, 2 per corner at pc.vf_jk.
layout(std430, set = 0, binding = 1) readonly buffer Topo { uint topo[]; };
layout(std430, set = 0, binding = 2) writeonly buffer Geo { vec4 geo[]; };  // n, mass
layout(std430, set = 0, binding = 3) writeonly buffer Curv { vec2 curv[]; };  // H, row bound
layout(std430, set = 0, binding = 4) readonly buffer FaceSlot { uvec2 face_slot[]; };  // inside, outside
layout(std430, set = 0, binding = 5) readonly buffer VertexSlot { uint vertex_slot[]; };  // patch slot or ~0u
layout(std430, set = 0, binding = 6) writeonly buffer Partial { float partial[]; };
layout(push_constant) uniform Push {
  uint n_vertices;
  uint vf_corner;
  uint vf_jk;
  uint sums;       // 1: also the volume sums
  uint n_slots;    // materials, then patches
  uint slot_base;  // this dispatch sums slots slot_base .. slot_base + kSlots − 1
  uint pad0, pad1;
  vec4 centre;
} pc;

const uint kSlots = 16;
shared float shared_sums[gl_WorkGroupSize.x * kSlots];

void main() {
  const uint i = gl_GlobalInvocationID.x, l = gl_LocalInvocationID.x;
  const bool sums = pc.sums != 0u;
  float acc[kSlots];
  for (uint s = 0u; s < kSlots; ++s) acc[s] = 0.0;
  if (i < pc.n_vertices) {
    const vec3 xi = pos[i].xyz;
    vec3 grad = vec3(0.0), lap = vec3(0.0);
    float cot_abs = 0.0;
    for (uint k = topo[i]; k < topo[i + 1u]; ++k) {
      const uvec2 jk = uvec2(topo[pc.vf_jk + 2u * k], topo[pc.vf_jk + 2u * k + 1u]);
      const vec3 xj = pos[jk.x].xyz;
      const vec3 xk = pos[jk.y].xyz;
      const vec3 cr = cross(xj - xi, xk - xi);
      grad += cr / 6.0;
      const float cot_j = clamped_cot(xi - xj, xk - xj);
      const float cot_k = clamped_cot(xi - xk, xj - xk);
      lap += cot_k * (xi - xj) + cot_j * (xi - xk);
      cot_abs += abs(cot_j) + abs(cot_k);
      if (sums) {
        // (centre, i, j, k) has the face's orientation: a third of its volume per corner.
        const vec3 a = xi - pc.centre.xyz, b = xj - pc.centre.xyz, c = xk - pc.centre.xyz;
        const float vol = dot(a, cross(b, c)) / 18.0;
        const uvec2 fs = face_slot[topo[pc.vf_corner + k] / 3u];
        if (fs.x - pc.slot_base < kSlots) acc[fs.x - pc.slot_base] += vol;
        if (fs.y - pc.slot_base < kSlots) acc[fs.y - pc.slot_base] -= vol;
      }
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
    if (sums) {
      const uint vs = vertex_slot[i];
      if (vs - pc.slot_base < kSlots) acc[vs - pc.slot_base] += mass;
    }
  }
  if (!sums) return;  // uniform: every invocation of the dispatch takes the same branch
  for (uint s = 0u; s < kSlots; ++s) shared_sums[l * kSlots + s] = acc[s];
  barrier();
  for (uint h = gl_WorkGroupSize.x / 2u; h > 0u; h >>= 1u) {
    if (l < h)
      for (uint s = 0u; s < kSlots; ++s) shared_sums[l * kSlots + s] += shared_sums[(l + h) * kSlots + s];
    barrier();
  }
  if (l < kSlots && pc.slot_base + l < pc.n_slots) partial[gl_WorkGroupID.x * pc.n_slots + pc.slot_base + l] = shared_sums[l];
}
