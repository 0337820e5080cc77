#version 450
#extension GL_GOOGLE_include_directive : require
// Assignment sweep of the CVT segmentation (engine cvt_assign): every clustered voxel of the slab takes
// the generator with the smallest edge-weighted distance (first minimum on ties), computed from the ring
// counts of the current labels (use_counts = 0: intensity only). Writes `next` and one count of changed
// voxels per workgroup into changed[first_partial + group].
#include "segment_common.glsl"

layout(local_size_x_id = 0) in;
layout(std430, set = 0, binding = 0) readonly buffer G { float g[]; };
layout(std430, set = 0, binding = 1) readonly buffer Counts { uint counts[]; };
layout(std430, set = 0, binding = 2) readonly buffer Prev { uint prev[]; };
layout(std430, set = 0, binding = 3) writeonly buffer Next { uint next[]; };
layout(std430, set = 0, binding = 4) readonly buffer Table { float table[]; };
layout(std430, set = 0, binding = 5) readonly buffer Centroids { float centres[]; };
layout(std430, set = 0, binding = 6) writeonly buffer Changed { uint changed[]; };
layout(push_constant) uniform Push {
  uint base;         // global voxel index of window element 0
  uint first;        // first global voxel of this dispatch
  uint count;        // voxels in this dispatch
  uint classes;
  uint words;        // uints of counts per voxel
  uint use_counts;
  uint first_partial;
} pc;

shared uint s_changed;

void main() {
  if (gl_LocalInvocationID.x == 0u) s_changed = 0u;
  barrier();
  const uint t = gl_GlobalInvocationID.x;
  if (t < pc.count) {
    const uint v = pc.first + t - pc.base;
    const uint old = prev[v];
    if (old != SEG_OUTSIDE) {
      const float f = g[v];
      uint m = 0u;
      float w = 0.0;
      if (pc.use_counts != 0u) {
        for (uint k = 0u; k < pc.classes; ++k) m += seg_count(counts[v * pc.words + k / 2u], k);
        w = table[m];
      }
      uint best = 0u;
      float best_d = 0.0;
      for (uint k = 0u; k < pc.classes; ++k) {
        const uint notk = pc.use_counts != 0u ? m - seg_count(counts[v * pc.words + k / 2u], k) : 0u;
        const float d = seg_distance2(f, centres[k], w, notk);
        if (k == 0u || d < best_d) {
          best = k;
          best_d = d;
        }
      }
      next[v] = best;
      if (best != old) atomicAdd(s_changed, 1u);
    } else {
      next[v] = SEG_OUTSIDE;
    }
  }
  barrier();
  if (gl_LocalInvocationID.x == 0u) changed[pc.first_partial + gl_WorkGroupID.x] = s_changed;
}
