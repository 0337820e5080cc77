#include <hewmesh/error.h>
#include <hewmesh/flow/flow_arrays.h>
#include <hewmesh/flow/gho_flow_float.h>
#include <hewmesh/core/progress_meter.h>
#include <hewmesh/core/stopwatch.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace hewmesh::flow {

namespace {

using Vec = Eigen::Vector3f;

constexpr float kCotClamp = float(kGhoCotClamp);
constexpr std::size_t kGrain = 2048;

Vec xyz(const std::array<float, 4>& p) { return {p[0], p[1], p[2]}; }

// flow_common.glsl: corner_cot and face_gradients.
// inv_s = 1 / s (one division per corner for both of its cotangents).
float corner_cot(float c, float s, float inv_s) {
  if (s <= 1e-30f) return c >= 0.0f ? kCotClamp : -kCotClamp;
  return std::clamp(c * inv_s, -kCotClamp, kCotClamp);
}

struct FaceGradients {
  Vec g0, g1, g2, normal;
  float area = 0;
};

FaceGradients face_gradients(const Vec& a, const Vec& b, const Vec& c) {
  FaceGradients f;
  const Vec cr = (b - a).cross(c - a);
  const float twice = cr.norm();
  f.area = 0.5f * twice;
  if (twice <= 1e-30f) {
    f.normal = f.g0 = f.g1 = f.g2 = Vec::Zero();
    return f;
  }
  const float inv = 1.0f / twice;  // one division (the shader divides each; equal to rounding)
  f.normal = cr * inv;
  f.g0 = f.normal.cross(c - b) * inv;
  f.g1 = f.normal.cross(a - c) * inv;
  f.g2 = f.normal.cross(b - a) * inv;
  return f;
}

template <class F>
void each(std::size_t n, F&& f) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) f(i);
  });
}

// The device buffers of smooth_surface_gpu, as host arrays.
struct State {
  const FlowArrays& a;
  std::size_t nv, nf;
  std::array<std::vector<std::array<float, 4>>, 2> pos;
  std::vector<std::array<float, 4>> geo, fan;  // n, mass; fan centroid
  std::vector<std::array<float, 2>> curv;      // H, row bound
  std::vector<float> faceq;                    // 3F box terms, then 3F rate terms
  std::vector<float> rate;                     // per vertex: the first sub-step's rate bound
  std::vector<float> offset;                   // per slot

  uint32_t topo(std::size_t k) const { return a.topo[k]; }

  // flow_vertex_geometry.comp
  void geometry(const std::vector<std::array<float, 4>>& x) {
    const uint32_t jk = a.base[3];
    each(nv, [&](std::size_t i) {
      const Vec xi = xyz(x[i]);
      Vec grad = Vec::Zero(), lap = Vec::Zero(), sum_j = Vec::Zero();
      float cot_abs = 0;
      for (uint32_t k = topo(i); k < topo(i + 1); ++k) {
        const Vec xj = xyz(x[topo(jk + 2 * k)]);
        const Vec xk = xyz(x[topo(jk + 2 * k + 1)]);
        sum_j += xj;
        const Vec c = (xj - xi).cross(xk - xi);
        grad += c / 6.0f;
        const float s = c.norm();
        const float inv_s = s <= 1e-30f ? 0.0f : 1.0f / s;
        const float cot_j = corner_cot((xi - xj).dot(xk - xj), s, inv_s);
        const float cot_k = corner_cot((xi - xk).dot(xj - xk), s, inv_s);
        lap += cot_k * (xi - xj) + cot_j * (xi - xk);
        cot_abs += std::abs(cot_j) + std::abs(cot_k);
      }
      const float mass = grad.norm();
      Vec n = Vec::Zero();
      float h = 0, rl = 0;
      if (mass > 1e-30f) {
        n = grad / mass;
        h = n.dot(lap) / (4.0f * mass);
        rl = cot_abs / (2.0f * mass);
      }
      geo[i] = {n.x(), n.y(), n.z(), mass};
      curv[i] = {h, rl};
      const uint32_t corners = topo(i + 1) - topo(i);
      const Vec m = corners > 0 ? Vec(sum_j / float(corners)) : xi;
      fan[i] = {m.x(), m.y(), m.z(), 0.0f};
    });
  }

  // flow_face_flux.comp
  void flux(const std::vector<std::array<float, 4>>& x, bool rates) {
    const std::size_t rb = 3 * nf;
    each(nf, [&](std::size_t f) {
      const uint32_t v[3] = {a.tri[3 * f], a.tri[3 * f + 1], a.tri[3 * f + 2]};
      const Vec p[3] = {xyz(x[v[0]]), xyz(x[v[1]]), xyz(x[v[2]])};
      const Vec nv3[3] = {xyz(geo[v[0]]), xyz(geo[v[1]]), xyz(geo[v[2]])};
      const FaceGradients fg = face_gradients(p[0], p[1], p[2]);
      const Vec e01 = p[1] - p[0];
      for (std::size_t c = 0; c < 3; ++c) faceq[3 * f + c] = 0.0f;
      if (rates)
        for (std::size_t c = 0; c < 3; ++c) faceq[rb + 3 * f + c] = 0.0f;
      const float l01 = e01.norm();
      if (fg.area <= 1e-30f || l01 <= 1e-30f) return;
      const Vec u = e01 * (1.0f / l01);
      const Vec w = fg.normal.cross(u);
      float m00 = 0, m01 = 0, m11 = 0, m12 = 0, m22 = 0, r0 = 0, r1 = 0, r2 = 0;
      for (int e = 0; e < 3; ++e) {
        const int from = (e + 1) % 3, to = (e + 2) % 3;  // edges (1,2), (2,0), (0,1)
        const Vec ed = p[to] - p[from];
        const Vec dn = nv3[to] - nv3[from];
        const float eu = ed.dot(u), ew = ed.dot(w), nu = dn.dot(u), nw = dn.dot(w);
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
      if (std::abs(det) <= 1e-30f) return;
      const float inv_det = 1.0f / det;
      const float s11 = (r0 * (m11 * m22 - m12 * m12) - m01 * (r1 * m22 - m12 * r2)) * inv_det;
      const float s12 = (m00 * (r1 * m22 - m12 * r2) - r0 * (m01 * m22)) * inv_det;
      const float s22 = (m00 * (m11 * r2 - r1 * m12) - m01 * (m01 * r2) + r0 * (m01 * m12)) * inv_det;
      const float mean = 0.5f * (s11 + s22), half_d = 0.5f * (s11 - s22);
      const float r = std::sqrt(half_d * half_d + s12 * s12);
      const float l1 = std::abs(mean + r), l2 = std::abs(mean - r);
      const float iso = 0.5f * (l1 + l2), aniso = r > 1e-30f ? 0.5f * (l2 - l1) / r : 0.0f;
      const float chi_t = a.face_chi[f];
      const Vec gradH = curv[v[0]][0] * fg.g0 + curv[v[1]][0] * fg.g1 + curv[v[2]][0] * fg.g2;
      const float gu = gradH.dot(u), gw = gradH.dot(w);
      const float au = iso * gu + aniso * (half_d * gu + s12 * gw);
      const float aw = iso * gw + aniso * (s12 * gu - half_d * gw);
      const Vec q = fg.area * chi_t * (au * u + aw * w);
      faceq[3 * f] = fg.g0.dot(q);
      faceq[3 * f + 1] = fg.g1.dot(q);
      faceq[3 * f + 2] = fg.g2.dot(q);
      if (!rates) return;
      const float n0 = fg.g0.norm(), n1 = fg.g1.norm(), n2 = fg.g2.norm();
      const float row = fg.area * chi_t * std::max(l1, l2) * (n0 + n1 + n2);
      faceq[rb + 3 * f] = row * n0;
      faceq[rb + 3 * f + 1] = row * n1;
      faceq[rb + 3 * f + 2] = row * n2;
    });
  }

  // flow_rate.comp (vertex_rate_bound): the largest bound, each vertex's in rate[i].
  float rates() {
    const uint32_t vf_corner = a.base[0], vv_offset = a.base[1], vv_neighbor = a.base[2];
    const std::size_t corner_rate = 3 * nf;
    each(nv, [&](std::size_t i) {
      float r = 0;
      const float mass = geo[i][3];
      if (a.info[i][1] != 0.0f && mass > 1e-30f) {
        float row = 0, rl = curv[i][1];
        for (uint32_t k = topo(i); k < topo(i + 1); ++k) row += faceq[corner_rate + topo(vf_corner + k)];
        for (uint32_t k = topo(vv_offset + i); k < topo(vv_offset + i + 1); ++k) rl = std::max(rl, curv[topo(vv_neighbor + k)][1]);
        r = row / mass * rl;
      }
      rate[i] = r;
    });
    return max_rate();
  }

  float max_rate() const {
    return tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, nv, 4 * kGrain), 0.0f,
        [&](const tbb::blocked_range<std::size_t>& r, float m) {
          for (std::size_t i = r.begin(); i < r.end(); ++i) m = std::max(m, rate[i]);
          return m;
        },
        [](float x, float y) { return std::max(x, y); });
  }

  // flow_update.comp: out = x + h · v; in a first sub-step the rate bounds (returns their maximum).
  float update(const std::vector<std::array<float, 4>>& x, std::vector<std::array<float, 4>>& out, float dt,
               float tangential, float rate_cap, bool first) {
    const uint32_t vf_corner = a.base[0], jk = a.base[3];
    const std::size_t corner_rate = 3 * nf;
    each(nv, [&](std::size_t i) {
      const std::array<float, 4>& xi = x[i];
      const std::array<float, 4>& g = geo[i];
      const std::array<float, 2>& inf = a.info[i];
      if (inf[1] == 0.0f || g[3] <= 1e-30f) {
        out[i] = xi;
        if (first) rate[i] = 0;
        return;
      }
      float box = 0, row = 0, rl = curv[i][1];
      const uint32_t b = topo(i), e = topo(i + 1);
      if (first) {
        for (uint32_t k = b; k < e; ++k) {
          const uint32_t c = topo(vf_corner + k);
          box -= faceq[c];
          row += faceq[corner_rate + c];
          rl = std::max(rl, curv[topo(jk + 2 * k)][1]);
        }
      } else {
        for (uint32_t k = b; k < e; ++k) box -= faceq[topo(vf_corner + k)];
      }
      box /= g[3];
      const Vec n = xyz(g);
      Vec d = xyz(fan[i]) - xyz(xi);
      d -= n * n.dot(d);
      float rate_i;
      if (first) {
        rate_i = row / g[3] * rl;
        rate[i] = rate_i;
      } else {
        rate_i = rate[i];
      }
      const float h = rate_cap > 0.0f && rate_i > rate_cap ? dt * (rate_cap / rate_i) : dt;
      const Vec y = xyz(xi) + h * (box * n + tangential * inf[0] * d);
      out[i] = {y.x(), y.y(), y.z(), xi[3]};
    });
    return first ? max_rate() : 0.0f;
  }

  // flow_correct.comp
  void correct(std::vector<std::array<float, 4>>& x) {
    each(nv, [&](std::size_t i) {
      const uint32_t s = a.vertex_slot[i];
      if (s == ~0u) return;
      for (std::size_t d = 0; d < 3; ++d) x[i][d] += offset[s] * geo[i][d];
    });
  }
};

}  // namespace

GhoFlowReport smooth_surface_float(SurfaceMesh& mesh, const GhoFlowParams& p, uint32_t sort_chunk,
                                   const Progress& progress) {
  if (p.flow == FlowKind::Laplace || p.flow == FlowKind::None) {
    GhoFlowReport r = smooth_surface(mesh, p, progress);
    r.device = "cpu (" + std::string(to_string(p.flow)) + ")";
    return r;
  }
  const core::Stopwatch t0;
  core::ProgressMeter meter(progress);
  if (p.steps < 0 || !(p.dt > 0) || !(p.cfl_safety > 0)) fail(ErrorKind::InvalidInput, "smooth: steps must be ≥ 0 and dt, cfl_safety > 0");
  GhoFlowReport r;
  r.flow = p.flow;
  r.device = "cpu-float";
  const SurfaceTopology topo = build_surface_topology(mesh);
  meter.check_cancelled();
  r.free_vertices = topo.free_count();
  r.fixed_vertices = mesh.vertices.size() - r.free_vertices;
  r.volume_before = material_volumes(mesh);
  const std::vector<Eigen::Vector3d> original = mesh.vertices;
  const FlowFrame frame = flow_frame(mesh);
  const std::size_t nv = mesh.vertices.size(), nf = mesh.triangles.size();
  const std::vector<double> chi = flow_weights(mesh, topo, p, &r);
  meter.check_cancelled();
  r.setup_seconds = t0.seconds();
  if (nv == 0 || nf == 0 || p.steps == 0) {
    finish_flow_report(mesh, original, r);
    r.seconds = t0.seconds();
    return r;
  }
  FlowArrays arr = build_flow_arrays(mesh, topo, chi, frame, r.volume_before, sort_chunk);
  State s{arr, nv, nf, {arr.pos, arr.pos}, {}, {}, {}, {}, {}, {}};
  s.geo.resize(nv);
  s.fan.resize(nv);
  s.curv.resize(nv);
  s.faceq.assign(6 * nf, 0.0f);
  s.rate.assign(nv, 0.0f);
  s.offset.assign(std::max<std::size_t>(arr.n_slots, 1), 0.0f);
  const core::Stopwatch tk;
  auto timed = [&](const char* label, auto&& f) {
    const core::Stopwatch t;
    f();
    r.kernel_breakdown[label] += t.seconds();
  };
  int cur = 0;
  bool pending_correction = false;
  // The rate bound of the input plans the first step; each step's first update evaluates the bounds
  // again and their maximum plans the next step (as smooth_surface_gpu does).
  timed("flow_vertex_geometry", [&] { s.geometry(s.pos[0]); });
  timed("flow_face_flux", [&] { s.flux(s.pos[0], true); });
  double planning_rate = 0;
  timed("flow_rate", [&] { planning_rate = s.rates(); });
  for (int step = 0; step < p.steps; ++step) {
    meter.check_cancelled();
    const SubstepPlan plan = substep_plan_for_rate(planning_rate, p);
    r.cfl_limited_steps += plan.limited ? 1 : 0;
    r.substeps += plan.count;
    if (pending_correction) timed("flow_correct", [&] { s.correct(s.pos[cur]); });
    for (int k = 0; k < plan.count; ++k) {
      timed("flow_vertex_geometry", [&] { s.geometry(s.pos[cur]); });
      timed("flow_face_flux", [&] { s.flux(s.pos[cur], k == 0); });
      timed("flow_update", [&] {
        const float m = s.update(s.pos[cur], s.pos[1 - cur], float(plan.dt_sub), float(p.tangential), float(plan.rate_cap), k == 0);
        if (k == 0) planning_rate = double(m);
      });
      cur = 1 - cur;
    }
    // The correction uses the last sub-step's vertex pass (at that sub-step's start), as the device does.
    if (p.preserve_volume) {
      double worst = 0;
      if (!p.target_volumes.empty()) set_flow_target(arr, frame, flow_volume_target(p, r.volume_before, step + 1));
      s.offset = flow_volume_offsets(arr, slot_sums(arr, s.pos[cur], s.geo), worst, topo.patch_pairs);
      r.max_step_volume_drift = std::max(r.max_step_volume_drift, worst);
      pending_correction = true;
    }
    ++r.steps;
    if (meter.reporting()) meter.report(double(r.steps) / p.steps, "step " + std::to_string(r.steps) + " of " + std::to_string(p.steps));
  }
  if (pending_correction) timed("flow_correct", [&] { s.correct(s.pos[cur]); });
  r.kernel_seconds = tk.seconds();
  write_back_positions(arr, topo, frame, s.pos[cur], mesh);
  finish_features(mesh, topo, p, flow_final_volumes(p, r.volume_before), r);
  finish_flow_report(mesh, original, r);
  r.seconds = t0.seconds();
  return r;
}

}  // namespace hewmesh::flow
