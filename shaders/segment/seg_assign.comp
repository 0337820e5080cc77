#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
// Assignment sweep of the CVT segmentation (engine cvt_assign): every clustered voxel of the slab takes
// the generator with the smallest edge-weighted distance plus its class offset (first minimum on ties),
// computed from the ring counts of the current labels (use_counts = 0: intensity only). Centroids holds
// the L generators, then L offsets (zeros outside the volume-unbiased assignment). Writes `next` and one count of changed
// voxels per workgroup into changed[first_partial + group]. Each invocation handles per_thread voxels
// (strided by the workgroup size), so the workgroup's barriers are paid once per 256 · per_thread voxels.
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
  uint per_thread;
} pc;

shared uint s_changed;

void main() {
  if (gl_LocalInvocationID.x == 0u) s_changed = 0u;
  barrier();
  const uint wg = gl_WorkGroupSize.x;
  const uint start = gl_WorkGroupID.x * wg * pc.per_thread + gl_LocalInvocationID.x;
  uint my_changed = 0u;
  for (uint s = 0u; s < pc.per_thread; ++s) {
    const uint t = start + s * wg;
    if (t >= pc.count) break;
    const uint v = pc.first + t - pc.base;
    const uint old = prev[v];
    if (old == SEG_OUTSIDE) {
      next[v] = SEG_OUTSIDE;
      continue;
    }
    const float f = g[v];
    uint m = 0u;
    float w = 0.0;
    uint best = 0u;
    float best_d = 0.0;
    if (pc.classes <= 8u) {  // L <= 8: the count words and distances stay in registers
      uint cw[4];
      [[unroll]] for (uint i = 0u; i < 4u; ++i) {
        cw[i] = pc.use_counts != 0u && i < pc.words ? counts[v * pc.words + i] : 0u;
        m += (cw[i] & 0xFFFFu) + (cw[i] >> 16);
      }
      if (pc.use_counts != 0u) w = table[m];
      [[unroll]] for (uint k = 0u; k < 8u; ++k)
        if (k < pc.classes) {
          const uint notk = pc.use_counts != 0u ? m - ((cw[k / 2u] >> (16u * (k & 1u))) & 0xFFFFu) : 0u;
          const float d = seg_distance2(f, centres[k], w, notk) + centres[pc.classes + k];
          if (k == 0u || d < best_d) {
            best = k;
            best_d = d;
          }
        }
    } else {
      if (pc.use_counts != 0u) {
        for (uint k = 0u; k < pc.words; ++k) {
          const uint word = counts[v * pc.words + k];
          m += (word & 0xFFFFu) + (word >> 16);
        }
        w = table[m];
      }
      for (uint k = 0u; k < pc.classes; ++k) {
        const uint notk = pc.use_counts != 0u ? m - seg_count(counts[v * pc.words + k / 2u], k) : 0u;
        const float d = seg_distance2(f, centres[k], w, notk) + centres[pc.classes + k];
        if (k == 0u || d < best_d) {
          best = k;
          best_d = d;
        }
      }
    }
    next[v] = best;
    if (best != old) ++my_changed;
  }
  if (my_changed != 0u) atomicAdd(s_changed, my_changed);
  barrier();
  if (gl_LocalInvocationID.x == 0u) changed[pc.first_partial + gl_WorkGroupID.x] = s_changed;
}
