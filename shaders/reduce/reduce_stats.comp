#version 450
#extension GL_GOOGLE_include_directive : require
// Sum (compensated), min and max of n floats. Each invocation walks the array with a grid stride keeping
// a TwoSum-compensated float sum; the workgroup combines lanes in shared memory, carrying the rounding
// error of every addition; one vec4 (sum, compensation, min, max) per workgroup goes to `partial`,
// starting at pc.first_partial. The host adds the partials in double. Workgroup size: a power of two.
#include "reduce_common.glsl"

layout(local_size_x_id = 0) in;
layout(std430, set = 0, binding = 0) readonly buffer Data { float x[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Partials { vec4 partial[]; };
layout(push_constant) uniform Push {
  uint n;
  uint first_partial;
} pc;

shared float s_sum[gl_WorkGroupSize.x];
shared float s_err[gl_WorkGroupSize.x];
shared float s_min[gl_WorkGroupSize.x];
shared float s_max[gl_WorkGroupSize.x];

void main() {
  const uint lid = gl_LocalInvocationID.x;
  const uint stride = gl_NumWorkGroups.x * gl_WorkGroupSize.x;
  float sum = 0.0, err = 0.0, mn = HEWMESH_INF, mx = -HEWMESH_INF;
  for (uint i = gl_GlobalInvocationID.x; i < pc.n; i += stride) {
    float v = x[i];
    float e;
    two_sum(sum, v, sum, e);
    err += e;
    mn = min(mn, v);
    mx = max(mx, v);
  }
  s_sum[lid] = sum;
  s_err[lid] = err;
  s_min[lid] = mn;
  s_max[lid] = mx;
  barrier();
  for (uint s = gl_WorkGroupSize.x / 2u; s > 0u; s >>= 1u) {
    if (lid < s) {
      float t, e;
      two_sum(s_sum[lid], s_sum[lid + s], t, e);
      s_sum[lid] = t;
      s_err[lid] = s_err[lid] + s_err[lid + s] + e;
      s_min[lid] = min(s_min[lid], s_min[lid + s]);
      s_max[lid] = max(s_max[lid], s_max[lid + s]);
    }
    barrier();
  }
  if (lid == 0u) partial[pc.first_partial + gl_WorkGroupID.x] = vec4(s_sum[0], s_err[0], s_min[0], s_max[0]);
}
