#version 450
#extension GL_GOOGLE_include_directive : require
// Energy and centroid-update sums of the CVT segmentation (engine cvt_update). method 0 k-means,
// 1 EWCVT (weight 1 on the voxel's own class, energy = its distance²), 2 HEWCVT (weights u_k² with the
// harmonic membership u_k = d_k⁻² / Σ_l d_l⁻², energy L / Σ_l d_l⁻², a zero distance takes all the
// weight). Each workgroup writes 1 + 2L floats at partial[(first_partial + group) * (1 + 2L)]: energy,
// then Σ w·g per class, then Σ w per class; the host adds them in double.
#include "segment_common.glsl"

layout(local_size_x_id = 0) in;
layout(std430, set = 0, binding = 0) readonly buffer G { float g[]; };
layout(std430, set = 0, binding = 1) readonly buffer Counts { uint counts[]; };
layout(std430, set = 0, binding = 2) readonly buffer Labels { uint labels[]; };
layout(std430, set = 0, binding = 3) readonly buffer Table { float table[]; };
layout(std430, set = 0, binding = 4) readonly buffer Centroids { float centres[]; };
layout(std430, set = 0, binding = 5) writeonly buffer Partials { float partial[]; };
layout(push_constant) uniform Push {
  uint base;
  uint first;
  uint count;
  uint classes;
  uint words;
  uint method;
  uint first_partial;
} pc;

shared float s_red[gl_WorkGroupSize.x];

float workgroup_sum(float x) {
  const uint lid = gl_LocalInvocationID.x;
  s_red[lid] = x;
  barrier();
  for (uint s = gl_WorkGroupSize.x / 2u; s > 0u; s >>= 1u) {
    if (lid < s) s_red[lid] += s_red[lid + s];
    barrier();
  }
  const float r = s_red[0];
  barrier();
  return r;
}

float dist2(uint v, float f, uint m, float w, uint k) {
  const uint notk = w != 0.0 ? m - seg_count(counts[v * pc.words + k / 2u], k) : 0u;
  return seg_distance2(f, centres[k], w, notk);
}

void main() {
  const uint t = gl_GlobalInvocationID.x;
  bool live = false;
  uint v = 0u, own = 0u, m = 0u, zero = 0xFFFFFFFFu;
  float f = 0.0, w = 0.0, S = 0.0, energy = 0.0;
  if (t < pc.count) {
    v = pc.first + t - pc.base;
    own = labels[v];
    live = own != SEG_OUTSIDE;
  }
  if (live) {
    f = g[v];
    if (pc.method != 0u) {
      for (uint k = 0u; k < pc.classes; ++k) m += seg_count(counts[v * pc.words + k / 2u], k);
      w = table[m];
    }
    if (pc.method != 2u) {
      energy = dist2(v, f, m, w, own);
    } else {
      for (uint k = 0u; k < pc.classes; ++k) {
        const float d = dist2(v, f, m, w, k);
        if (zero == 0xFFFFFFFFu && d <= 0.0) zero = k;
        S += 1.0 / d;
      }
      if (zero == 0xFFFFFFFFu) energy = float(pc.classes) / S;
    }
  }
  const uint stride = 1u + 2u * pc.classes;
  const uint out_base = (pc.first_partial + gl_WorkGroupID.x) * stride;
  float e = workgroup_sum(energy);
  if (gl_LocalInvocationID.x == 0u) partial[out_base] = e;
  for (uint k = 0u; k < pc.classes; ++k) {
    float wk = 0.0;
    if (live) {
      if (pc.method != 2u) wk = own == k ? 1.0 : 0.0;
      else if (zero != 0xFFFFFFFFu) wk = zero == k ? 1.0 : 0.0;
      else {
        const float u = 1.0 / (dist2(v, f, m, w, k) * S);
        wk = u * u;
      }
    }
    const float a = workgroup_sum(wk * f);
    const float b = workgroup_sum(wk);
    if (gl_LocalInvocationID.x == 0u) {
      partial[out_base + 1u + k] = a;
      partial[out_base + 1u + pc.classes + k] = b;
    }
  }
}
