#version 450
// Flat-shaded mesh faces, pulled from a storage buffer: one vertex per triangle corner, 12 floats each:
// position (world mm), face normal, colour (linear 0..1), the corner's barycentric coordinate (for
// element edges). Legends use the same layout with positions already in clip space (mvp = identity).
layout(push_constant) uniform Push {
  mat4 mvp;
  vec4 light;  // xyz: direction towards the light (world), w: edge darkening 0..1
} pc;
layout(std430, set = 0, binding = 0) readonly buffer Vertices { float v[]; } vertices;
layout(location = 0) out vec3 v_normal;
layout(location = 1) out vec3 v_colour;
layout(location = 2) out vec3 v_bary;
vec3 at(uint base) { return vec3(vertices.v[base], vertices.v[base + 1], vertices.v[base + 2]); }
void main() {
  uint b = uint(gl_VertexIndex) * 12u;
  v_normal = at(b + 3u);
  v_colour = at(b + 6u);
  v_bary = at(b + 9u);
  gl_Position = pc.mvp * vec4(at(b), 1.0);
}
