// Shared geometry of the GHO flow kernels (shaders/flow): the float versions of the helpers in
// engine/flow/gho_kernels.cpp. Positions are vec4 (xyz, w unused); triangles are 3 uints each.
#ifndef HEWMESH_FLOW_COMMON_GLSL
#define HEWMESH_FLOW_COMMON_GLSL

const float kCotClamp = 100.0;  // = kGhoCotClamp

// The cotangent of a triangle's corner from its edges' dot product c and the triangle's doubled area s
// (= |a × b| for the corner's two edges a, b, the same at every corner).
float corner_cot(float c, float s) {
  if (s <= 1e-30) return c >= 0.0 ? kCotClamp : -kCotClamp;
  return clamp(c / s, -kCotClamp, kCotClamp);
}

// Hat-function gradients of triangle (a, b, c), its unit normal and area (all zero when degenerate).
struct FaceGradients {
  vec3 g0, g1, g2;
  vec3 normal;
  float area;
};

FaceGradients face_gradients(vec3 a, vec3 b, vec3 c) {
  FaceGradients f;
  vec3 cr = cross(b - a, c - a);
  float twice = length(cr);
  f.area = 0.5 * twice;
  if (twice <= 1e-30) {
    f.normal = vec3(0.0);
    f.g0 = f.g1 = f.g2 = vec3(0.0);
    return f;
  }
  f.normal = cr / twice;
  f.g0 = cross(f.normal, c - b) / twice;
  f.g1 = cross(f.normal, a - c) / twice;
  f.g2 = cross(f.normal, b - a) / twice;
  return f;
}

#endif
