// Shared declarations of the segmentation kernels (shaders/segment). Per-voxel arrays are bound as one
// window [base, base + binding range) of the whole volume (z-slab tiling for volumes larger than one
// binding); a voxel's global index v is at window index v - base. Labels are uint per voxel: 0..L-1,
// SEG_OUTSIDE for voxels that are not clustered, SEG_NONE for "no label yet" (initial counting).
// Ring counts are uint16 pairs packed in uints: class k of voxel v is half (k & 1) of word v*W + k/2.
#ifndef HEWMESH_SEGMENT_COMMON_GLSL
#define HEWMESH_SEGMENT_COMMON_GLSL

#define SEG_OUTSIDE 0xFFFFFFFFu
#define SEG_NONE 0xFFFFFFFEu

uint seg_count(uint word, uint k) { return (k & 1u) == 0u ? (word & 0xFFFFu) : (word >> 16); }

// The CPU reference's cvt_distance2: d·d + w·float(m − count), no fused multiply-add.
float seg_distance2(float f, float c, float w, uint notk) {
  precise float d = f - c;
  precise float dd = d * d;
  precise float e = w * float(notk);
  precise float r = dd + e;
  return r;
}

#endif
