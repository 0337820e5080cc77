#version 450
// Two-sided Lambert with ambient under a headlight; element edges darkened within ~1 pixel.
layout(push_constant) uniform Push {
  mat4 mvp;
  vec4 light;
} pc;
layout(location = 0) in vec3 v_normal;
layout(location = 1) in vec3 v_colour;
layout(location = 2) in vec3 v_bary;
layout(location = 0) out vec4 out_colour;
void main() {
  float shade = 0.35 + 0.65 * abs(dot(normalize(v_normal), normalize(pc.light.xyz)));
  vec3 rgb = v_colour * shade;
  if (pc.light.w > 0.0) {
    vec3 d = fwidth(v_bary);
    vec3 e = smoothstep(vec3(0.0), 1.5 * d, v_bary);
    float edge = 1.0 - min(min(e.x, e.y), e.z);
    rgb *= 1.0 - pc.light.w * edge;
  }
  out_colour = vec4(rgb, 1.0);
}
