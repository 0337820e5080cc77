#version 450
#extension GL_GOOGLE_include_directive : require
// GHO flow, pass 2 (CPU reference: gho_face_flux). One invocation per triangle: the shape operator S_T
// from the vertex-normal differences along its edges (Rusinkiewicz least squares in the face frame),
// the tensor |adj S_T| (eigenvalues |k2|, |k1| on the principal directions) and the flux
// q_T = area · χ_T · |adj S_T| ∇H_T; written per corner 3f + c as ∇φ_c · q_T (faceq[3f + c]) with the
// Gershgorin row terms area · χ_T max(|k1|,|k2|) · |∇φ_c| · Σ|∇φ_m| (faceq[3F + 3f + c]): flat scalars,
// so the vertex gathers load one float per corner (no dynamic vec4 component).
#include "flow_common.glsl"

layout(local_size_x_id = 0) in;
layout(std430, set = 0, binding = 0) readonly buffer Pos { vec4 pos[]; };
layout(std430, set = 0, binding = 1) readonly buffer Tri { uint tri[]; };
layout(std430, set = 0, binding = 2) readonly buffer Geo { vec4 geo[]; };
layout(std430, set = 0, binding = 3) readonly buffer Curv { vec2 curv[]; };  // H, row bound
layout(std430, set = 0, binding = 4) readonly buffer FaceChi { float face_chi[]; };  // χ_T, the mean of its vertices' χ
layout(std430, set = 0, binding = 5) writeonly buffer FaceQ { float faceq[]; };  // 3F box terms, then 3F rate terms
layout(push_constant) uniform Push {
  uint n_faces;
  uint rates;  // 1: also write the rate terms (only the first sub-step of a step reads them)
} pc;

void main() {
  const uint f = gl_GlobalInvocationID.x;
  if (f >= pc.n_faces) return;
  const uint v[3] = uint[3](tri[3u * f], tri[3u * f + 1u], tri[3u * f + 2u]);
  // Each vertex's position and normal loaded once (the edge loop below indexes these locals).
  const vec3 x[3] = vec3[3](pos[v[0]].xyz, pos[v[1]].xyz, pos[v[2]].xyz);
  const vec3 nv[3] = vec3[3](geo[v[0]].xyz, geo[v[1]].xyz, geo[v[2]].xyz);
  const FaceGradients fg = face_gradients(x[0], x[1], x[2]);
  const vec3 e01 = x[1] - x[0];
  const uint rb = 3u * pc.n_faces;
  const bool rates = pc.rates != 0u;
  for (uint c = 0u; c < 3u; ++c) faceq[3u * f + c] = 0.0;
  if (rates)
    for (uint c = 0u; c < 3u; ++c) faceq[rb + 3u * f + c] = 0.0;
  if (fg.area <= 1e-30 || length(e01) <= 1e-30) return;
  const vec3 u = normalize(e01);
  const vec3 w = cross(fg.normal, u);
  float m00 = 0.0, m01 = 0.0, m11 = 0.0, m12 = 0.0, m22 = 0.0, r0 = 0.0, r1 = 0.0, r2 = 0.0;
  for (int e = 0; e < 3; ++e) {
    const int from = (e + 1) % 3, to = (e + 2) % 3;  // edges (1,2), (2,0), (0,1)
    const vec3 ed = x[to] - x[from];
    const vec3 dn = nv[to] - nv[from];
    const float eu = dot(ed, u), ew = dot(ed, w), nu = dot(dn, u), nw = dot(dn, w);
    m00 += eu * eu;
    m01 += eu * ew;
    m11 += eu * eu + ew * ew;
    m12 += eu * ew;
    m22 += ew * ew;
    r0 += eu * nu;
    r1 += ew * nu + eu * nw;
    r2 += ew * nw;
  }
  const float det = m00 * (m11 * m22 - m12 * m12) - m01 * (m01 * m22);
  if (abs(det) <= 1e-30) return;
  const float s11 = (r0 * (m11 * m22 - m12 * m12) - m01 * (r1 * m22 - m12 * r2)) / det;
  const float s12 = (m00 * (r1 * m22 - m12 * r2) - r0 * (m01 * m22)) / det;
  const float s22 = (m00 * (m11 * r2 - r1 * m12) - m01 * (m01 * r2) + r0 * (m01 * m12)) / det;
  const float mean = 0.5 * (s11 + s22), half_d = 0.5 * (s11 - s22);
  const float r = sqrt(half_d * half_d + s12 * s12);
  const float l1 = abs(mean + r), l2 = abs(mean - r);
  const float iso = 0.5 * (l1 + l2), aniso = r > 1e-30 ? 0.5 * (l2 - l1) / r : 0.0;
  const float chi_t = face_chi[f];
  const vec3 gradH = curv[v[0]].x * fg.g0 + curv[v[1]].x * fg.g1 + curv[v[2]].x * fg.g2;
  const float gu = dot(gradH, u), gw = dot(gradH, w);
  const float au = iso * gu + aniso * (half_d * gu + s12 * gw);
  const float aw = iso * gw + aniso * (s12 * gu - half_d * gw);
  const vec3 q = fg.area * chi_t * (au * u + aw * w);
  faceq[3u * f] = dot(fg.g0, q);
  faceq[3u * f + 1u] = dot(fg.g1, q);
  faceq[3u * f + 2u] = dot(fg.g2, q);
  if (!rates) return;
  const vec3 norms = vec3(length(fg.g0), length(fg.g1), length(fg.g2));
  const vec3 rate = fg.area * chi_t * max(l1, l2) * (norms.x + norms.y + norms.z) * norms;
  faceq[rb + 3u * f] = rate.x;
  faceq[rb + 3u * f + 1u] = rate.y;
  faceq[rb + 3u * f + 2u] = rate.z;
}
