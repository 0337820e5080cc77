#version 450
#extension GL_GOOGLE_include_directive : require
// Incremental ring-count update (engine RingCounts::apply_changes): a clustered voxel whose label went
// from prev to next removes itself from the prev-count and adds itself to the next-count of each of its
// clustered ring neighbours (atomics on packed uint16 pairs; counts stay in [0, ring] so halves never
// carry or borrow). prev = SEG_NONE only adds (the initial full count). Most voxels do not change after
// the first iterations, so this costs O(changed × ring), not O(n × ring). The window must hold the
// slab's voxels and ω slices either side.
#include "segment_common.glsl"

layout(local_size_x_id = 0) in;
layout(std430, set = 0, binding = 0) readonly buffer Prev { uint prev[]; };
layout(std430, set = 0, binding = 1) readonly buffer Next { uint next[]; };
layout(std430, set = 0, binding = 2) buffer Counts { uint counts[]; };
layout(std430, set = 0, binding = 3) readonly buffer Offsets { ivec4 offsets[]; };  // dx, dy, dz, 0
layout(push_constant) uniform Push {
  uint base;
  uint first;
  uint count;
  uint words;
  uint nx, ny, nz;
  uint ring;
} pc;

void main() {
  const uint t = gl_GlobalInvocationID.x;
  if (t >= pc.count) return;
  const uint gv = pc.first + t;
  const uint v = gv - pc.base;
  const uint l = next[v];
  const uint o = prev[v];
  if (l == SEG_OUTSIDE || l == o) return;
  const int x = int(gv % pc.nx), y = int((gv / pc.nx) % pc.ny), z = int(gv / (pc.nx * pc.ny));
  const uint add_word = l / 2u, add = 1u << (16u * (l & 1u));
  const bool remove = o != SEG_NONE;
  const uint sub_word = remove ? o / 2u : 0u, sub = remove ? (1u << (16u * (o & 1u))) : 0u;
  for (uint r = 0u; r < pc.ring; ++r) {
    const ivec3 q = ivec3(x, y, z) + offsets[r].xyz;
    if (any(lessThan(q, ivec3(0))) || q.x >= int(pc.nx) || q.y >= int(pc.ny) || q.z >= int(pc.nz)) continue;
    const uint j = uint(q.x) + pc.nx * (uint(q.y) + pc.ny * uint(q.z)) - pc.base;
    if (next[j] == SEG_OUTSIDE) continue;
    if (remove) atomicAdd(counts[j * pc.words + sub_word], -sub);
    atomicAdd(counts[j * pc.words + add_word], add);
  }
}
