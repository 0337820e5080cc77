#version 450
// One slice: the grey image windowed to [lo, hi] and labels blended with the report palette, exactly as
// render_slice (engine/report/slice_overlay.cpp) does on the CPU: rgb = (1 - a) * grey + a * palette[l].
// Texel row 0 is the top of the picture. palette[l].a = 0 hides label l.
layout(push_constant) uniform Push {
  vec4 rect;
  vec4 window;
  uvec4 counts;
} pc;
layout(set = 0, binding = 0) uniform sampler2D grey;
layout(set = 0, binding = 1) uniform usampler2D labels;
layout(std430, set = 0, binding = 2) readonly buffer Palette { vec4 colour[]; } palette;
layout(location = 0) in vec2 uv;
layout(location = 0) out vec4 out_colour;
void main() {
  ivec2 size = textureSize(grey, 0);
  ivec2 t = clamp(ivec2(uv * vec2(size)), ivec2(0), size - 1);
  float g = clamp((texelFetch(grey, t, 0).r - pc.window.x) / (pc.window.y - pc.window.x), 0.0, 1.0);
  vec3 rgb = vec3(g);
  if (pc.window.w > 0.5) {
    uint l = texelFetch(labels, t, 0).r;
    if (l != 0u && l < pc.counts.x) {
      vec4 p = palette.colour[l];
      if (p.a > 0.0) rgb = (1.0 - pc.window.z) * rgb + pc.window.z * p.rgb;
    }
  }
  out_colour = vec4(rgb, 1.0);
}
