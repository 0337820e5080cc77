#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
// Energy and centroid-update sums of the CVT segmentation (engine cvt_update). method 0 k-means,
// 1 EWCVT (weight 1 on the voxel's own class, energy = its distance²), 2 HEWCVT (weights u_k² with the
// harmonic membership u_k = d_k⁻² / Σ_l d_l⁻², energy L / Σ_l d_l⁻², a zero distance takes all the
// weight; with `interior`, voxels with a ring neighbour in another class add to the energy only).
//
// Cost: this pass must visit every clustered voxel (the centroids move, so every soft weight moves), so
// it is written to be bandwidth-bound: each invocation accumulates `per_thread` voxels (strided by the
// workgroup size, so a subgroup reads consecutive voxels) in private registers and the workgroup then
// reduces 1 + 2·SEG_BLOCK values in one shared-memory tree. (One tree per class per 256 voxels, as an
// earlier version did, costs 8 barriers per value, and a barrier on lavapipe is a coroutine switch of
// every invocation: that made this kernel 80% of the segmentation time.)
//
// Classes are handled in blocks of SEG_BLOCK: the dispatch for block [class_first, class_first + block)
// writes, per workgroup, 1 + 2·SEG_BLOCK floats at partial[(first_partial + group) · (1 + 2·SEG_BLOCK)]:
// the energy (only meaningful for class_first = 0), Σ w·g of the block's classes, Σ w of them. The host
// adds the partials in double.
#include "segment_common.glsl"

#define SEG_BLOCK 8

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
  uint class_first;  // first class of this dispatch's block
  uint per_thread;   // voxels per invocation
  uint interior;     // 1: HEWCVT centroid sums over interior voxels only (engine interior_centroids)
} pc;

const uint kValues = 1u + 2u * SEG_BLOCK;
shared float s_red[kValues * gl_WorkGroupSize.x];

float dist2(uint v, float f, uint m, float w, uint k) {
  const uint notk = w != 0.0 ? m - seg_count(counts[v * pc.words + k / 2u], k) : 0u;
  return seg_distance2(f, centres[k], w, notk);
}

void main() {
  const uint lid = gl_LocalInvocationID.x, wg = gl_WorkGroupSize.x;
  const uint c0 = pc.class_first;
  const uint block = min(uint(SEG_BLOCK), pc.classes - c0);
  const bool small = pc.classes <= uint(SEG_BLOCK);  // one block: all distances stay in registers
  float energy = 0.0;
  float a[SEG_BLOCK], b[SEG_BLOCK], d[SEG_BLOCK];
  [[unroll]] for (uint j = 0u; j < SEG_BLOCK; ++j) a[j] = b[j] = 0.0;
  const uint start = gl_WorkGroupID.x * wg * pc.per_thread + lid;
  for (uint s = 0u; s < pc.per_thread; ++s) {
    const uint t = start + s * wg;
    if (t >= pc.count) break;
    const uint v = pc.first + t - pc.base;
    const uint own = labels[v];
    if (own == SEG_OUTSIDE) continue;
    const float f = g[v];
    uint m = 0u;
    float w = 0.0;
    uint cw[SEG_BLOCK / 2];  // the voxel's count words, in registers when L <= SEG_BLOCK
    [[unroll]] for (uint i = 0u; i < SEG_BLOCK / 2u; ++i) cw[i] = 0u;
    if (pc.method != 0u) {
      if (small) {
        [[unroll]] for (uint i = 0u; i < SEG_BLOCK / 2u; ++i)
          if (i < pc.words) {
            cw[i] = counts[v * pc.words + i];
            m += (cw[i] & 0xFFFFu) + (cw[i] >> 16);
          }
      } else {
        for (uint k = 0u; k < pc.words; ++k) {
          const uint word = counts[v * pc.words + k];
          m += (word & 0xFFFFu) + (word >> 16);
        }
      }
      w = table[m];
    }
    if (pc.method != 2u) {
      energy += dist2(v, f, m, w, own);
      [[unroll]] for (uint j = 0u; j < SEG_BLOCK; ++j)
        if (own == c0 + j) {
          a[j] += f;
          b[j] += 1.0;
        }
      continue;
    }
    if (small) {
      [[unroll]] for (uint j = 0u; j < SEG_BLOCK; ++j) {
        const uint notk = w != 0.0 ? m - ((cw[j / 2u] >> (16u * (j & 1u))) & 0xFFFFu) : 0u;
        d[j] = j < block ? seg_distance2(f, centres[j], w, notk) : 1.0;
      }
    } else {
      [[unroll]] for (uint j = 0u; j < SEG_BLOCK; ++j) d[j] = j < block ? dist2(v, f, m, w, c0 + j) : 1.0;
    }
    // A voxel with a ring neighbour outside its own class is left out of the centroid sums (partial volume).
    const bool boundary = pc.interior != 0u && w != 0.0 && m != seg_count(counts[v * pc.words + own / 2u], own);
    uint zero = 0xFFFFFFFFu;
    float S = 0.0;
    if (small) {
      [[unroll]] for (uint j = 0u; j < SEG_BLOCK; ++j)
        if (j < block) {
          if (zero == 0xFFFFFFFFu && d[j] <= 0.0) zero = j;
          S += 1.0 / d[j];
        }
    } else {
      for (uint k = 0u; k < pc.classes; ++k) {
        const float dk = dist2(v, f, m, w, k);
        if (zero == 0xFFFFFFFFu && dk <= 0.0) zero = k;
        S += 1.0 / dk;
      }
    }
    if (zero != 0xFFFFFFFFu) {  // dist = 0: the harmonic energy is 0 and all the membership is on that generator
      if (boundary) continue;
      const uint j0 = zero - c0;  // wraps past SEG_BLOCK when the zero is in an earlier block
      [[unroll]] for (uint j = 0u; j < SEG_BLOCK; ++j)
        if (j0 == j) {
          a[j] += f;
          b[j] += 1.0;
        }
      continue;
    }
    energy += float(pc.classes) / S;
    if (boundary) continue;
    [[unroll]] for (uint j = 0u; j < SEG_BLOCK; ++j)
      if (j < block) {
        const float u = 1.0 / (d[j] * S);
        a[j] += u * u * f;
        b[j] += u * u;
      }
  }
  s_red[lid] = energy;
  [[unroll]] for (uint j = 0u; j < SEG_BLOCK; ++j) {
    s_red[(1u + j) * wg + lid] = a[j];
    s_red[(1u + SEG_BLOCK + j) * wg + lid] = b[j];
  }
  barrier();
  for (uint h = wg / 2u; h > 0u; h >>= 1u) {
    if (lid < h)
      for (uint q = 0u; q < kValues; ++q) s_red[q * wg + lid] += s_red[q * wg + lid + h];
    barrier();
  }
  if (lid < kValues) partial[(pc.first_partial + gl_WorkGroupID.x) * kValues + lid] = s_red[lid * wg];
}
