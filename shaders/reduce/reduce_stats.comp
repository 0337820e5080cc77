#version 450
#extension GL_GOOGLE_include_directive : require
// Sum (compensated), min and max of n floats, read as vec4s. Each invocation walks the array with a
// grid stride keeping TwoSum-compensated float sums in four lanes; lanes past n (in the last, partial
// vec4 of the binding) are masked. The workgroup combines lanes in shared memory, carrying the rounding
// error of every addition; one vec4 (sum, compensation, min, max) per workgroup goes to `partial`,
// starting at pc.first_partial. The host adds the partials in double. Workgroup size: a power of two.
// The binding's range must be a multiple of 16 bytes (the host rounds it up; buffers are padded).
#include "reduce_common.glsl"

layout(local_size_x_id = 0) in;
layout(std430, set = 0, binding = 0) readonly buffer Data { vec4 x4[]; };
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
  const uint n4 = pc.n / 4u;
  vec4 sum = vec4(0.0), err = vec4(0.0), mn = vec4(HEWMESH_INF), mx = vec4(-HEWMESH_INF);
  for (uint i = gl_GlobalInvocationID.x; i < n4; i += stride) {
    vec4 v = x4[i];
    vec4 e;
    two_sum4(sum, v, sum, e);
    err += e;
    mn = min(mn, v);
    mx = max(mx, v);
  }
  // The last partial vec4 (n not a multiple of 4): one invocation takes its valid lanes.
  const uint rest = pc.n - n4 * 4u;
  if (rest != 0u && gl_GlobalInvocationID.x == 0u) {
    vec4 v = x4[n4];
    for (uint k = 0u; k < rest; ++k) {
      float e;
      float s = sum[k];
      two_sum(s, v[k], s, e);
      sum[k] = s;
      err[k] += e;
      mn[k] = min(mn[k], v[k]);
      mx[k] = max(mx[k], v[k]);
    }
  }
  float t01, e01, t23, e23, t, e;
  two_sum(sum.x, sum.y, t01, e01);
  two_sum(sum.z, sum.w, t23, e23);
  two_sum(t01, t23, t, e);
  s_sum[lid] = t;
  s_err[lid] = (err.x + err.y) + (err.z + err.w) + (e01 + e23 + e);
  s_min[lid] = min(min(mn.x, mn.y), min(mn.z, mn.w));
  s_max[lid] = max(max(mx.x, mx.y), max(mx.z, mx.w));
  barrier();
  for (uint s = gl_WorkGroupSize.x / 2u; s > 0u; s >>= 1u) {
    if (lid < s) {
      float ts, es;
      two_sum(s_sum[lid], s_sum[lid + s], ts, es);
      s_sum[lid] = ts;
      s_err[lid] = s_err[lid] + s_err[lid + s] + es;
      s_min[lid] = min(s_min[lid], s_min[lid + s]);
      s_max[lid] = max(s_max[lid], s_max[lid + s]);
    }
    barrier();
  }
  if (lid == 0u) partial[pc.first_partial + gl_WorkGroupID.x] = vec4(s_sum[0], s_err[0], s_min[0], s_max[0]);
}
