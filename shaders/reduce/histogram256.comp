#version 450
// 256-bin histogram of n floats over [lo, lo + 256/scale): bin = uint(clamp((x - lo) * scale, 0, 255)),
// the same float arithmetic as the engine's histogram_bin(). Counts gather in shared memory per
// workgroup, then go to bins[pc.first_bin + b] with one atomic add per non-empty bin.
layout(local_size_x_id = 0) in;
layout(std430, set = 0, binding = 0) readonly buffer Data { float x[]; };
layout(std430, set = 0, binding = 1) buffer Bins { uint bins[]; };
layout(push_constant) uniform Push {
  uint n;
  uint first_bin;
  float lo;
  float scale;
} pc;

shared uint local_bins[256];

void main() {
  const uint lid = gl_LocalInvocationID.x;
  for (uint b = lid; b < 256u; b += gl_WorkGroupSize.x) local_bins[b] = 0u;
  barrier();
  const uint stride = gl_NumWorkGroups.x * gl_WorkGroupSize.x;
  for (uint i = gl_GlobalInvocationID.x; i < pc.n; i += stride) {
    precise float t = (x[i] - pc.lo) * pc.scale;
    t = clamp(t, 0.0, 255.0);
    atomicAdd(local_bins[uint(t)], 1u);
  }
  barrier();
  for (uint b = lid; b < 256u; b += gl_WorkGroupSize.x) {
    uint c = local_bins[b];
    if (c != 0u) atomicAdd(bins[pc.first_bin + b], c);
  }
}
