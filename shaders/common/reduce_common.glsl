// Shared helpers for reduction kernels.
#ifndef HEWMESH_REDUCE_COMMON_GLSL
#define HEWMESH_REDUCE_COMMON_GLSL

#define HEWMESH_INF uintBitsToFloat(0x7f800000u)

// Knuth's TwoSum: s + e == a + b exactly (round-to-nearest), for the compensated sums.
void two_sum(float a, float b, out float s, out float e) {
  precise float ps = a + b;
  precise float bb = ps - a;
  precise float pe = (a - (ps - bb)) + (b - bb);
  s = ps;
  e = pe;
}

void two_sum4(vec4 a, vec4 b, out vec4 s, out vec4 e) {
  precise vec4 ps = a + b;
  precise vec4 bb = ps - a;
  precise vec4 pe = (a - (ps - bb)) + (b - bb);
  s = ps;
  e = pe;
}

#endif
