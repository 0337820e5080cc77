#version 450
// A textured quad from gl_VertexIndex (triangle strip of 4): rect = (x0, y0, x1, y1) in NDC, y0 at the top.
layout(push_constant) uniform Push {
  vec4 rect;
  vec4 window;   // lo, hi, opacity, has_labels
  uvec4 counts;  // palette size
} pc;
layout(location = 0) out vec2 uv;
void main() {
  vec2 c = vec2(gl_VertexIndex & 1, (gl_VertexIndex >> 1) & 1);
  uv = c;
  gl_Position = vec4(mix(pc.rect.xy, pc.rect.zw, c), 0.0, 1.0);
}
