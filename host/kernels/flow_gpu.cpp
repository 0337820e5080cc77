#include <hewmesh/flow/volume_correction.h>
#include <hewmesh/gpu/buffer.h>
#include <hewmesh/gpu/flow_gpu.h>
#include <hewmesh/gpu/kernel.h>
#include <hewmesh/gpu/submit.h>
#include <hewmesh/shaders/registry.h>

#include <array>
#include <chrono>
#include <vector>

namespace hewmesh::gpu {

namespace {

struct GeometryPush {
  uint32_t n;
  uint32_t vf_corner;
};
struct CountPush {
  uint32_t n;
};
struct UpdatePush {
  uint32_t n;
  float dt;
  float tangential;
  uint32_t vf_corner, vv_offset, vv_neighbor;
};

template <class T>
TypedBuffer<T> upload(Context& ctx, const std::vector<T>& v) {
  TypedBuffer<T> b(ctx, v.size());
  if (!v.empty()) b.upload(std::span<const T>(v));
  return b;
}

// The four CSR arrays in one buffer (vf_offset first); returns the bases of the other three.
std::vector<uint32_t> pack_topology(const SurfaceTopology& t, std::array<uint32_t, 3>& base) {
  std::vector<uint32_t> out(t.vf_offset.begin(), t.vf_offset.end());
  int k = 0;
  for (const std::vector<int32_t>* v : {&t.vf_corner, &t.vv_offset, &t.vv_neighbor}) {
    base[static_cast<std::size_t>(k++)] = static_cast<uint32_t>(out.size());
    out.insert(out.end(), v->begin(), v->end());
  }
  return out;
}

}  // namespace

GhoFlowReport smooth_surface_gpu(Context& ctx, SurfaceMesh& mesh, const GhoFlowParams& p, uint32_t wg) {
  if (p.flow == FlowKind::Laplace || p.flow == FlowKind::None) {
    GhoFlowReport r = smooth_surface(mesh, p);
    r.device = "cpu (" + std::string(to_string(p.flow)) + " has no GPU kernel)";
    return r;
  }
  const auto t0 = std::chrono::steady_clock::now();
  if (p.steps < 0 || !(p.dt > 0) || !(p.cfl_safety > 0)) fail(ErrorKind::InvalidInput, "smooth: steps must be ≥ 0 and dt, cfl_safety > 0");
  GhoFlowReport r;
  r.flow = p.flow;
  r.device = ctx.info().name;
  const SurfaceTopology topo = build_surface_topology(mesh);
  r.free_vertices = topo.free_count();
  r.fixed_vertices = mesh.vertices.size() - r.free_vertices;
  r.volume_before = material_volumes(mesh);
  const std::vector<Eigen::Vector3d> original = mesh.vertices;
  const FlowFrame frame = flow_frame(mesh);
  const std::size_t nv = mesh.vertices.size(), nf = mesh.triangles.size();
  std::vector<Eigen::Vector3d> y(nv);
  for (std::size_t i = 0; i < nv; ++i) y[i] = (mesh.vertices[i] - frame.origin) / frame.scale;
  std::map<uint16_t, double> target;
  for (const auto& [mat, v] : r.volume_before) target[mat] = v / (frame.scale * frame.scale * frame.scale);
  const std::vector<double> chi = flow_weights(mesh, topo, p, &r);

  std::vector<uint32_t> tri(3 * nf);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) tri[3 * f + k] = static_cast<uint32_t>(mesh.triangles[f][k]);
  std::vector<std::array<float, 2>> info(nv);
  for (std::size_t i = 0; i < nv; ++i) info[i] = {float(chi[i]), topo.free[i] ? 1.0f : 0.0f};
  std::array<uint32_t, 3> base{};
  auto b_tri = upload(ctx, tri);
  auto b_topo = upload(ctx, pack_topology(topo, base));
  auto b_info = upload(ctx, info);
  std::array<TypedBuffer<std::array<float, 4>>, 2> b_pos{TypedBuffer<std::array<float, 4>>(ctx, nv),
                                                        TypedBuffer<std::array<float, 4>>(ctx, nv)};
  TypedBuffer<std::array<float, 4>> b_geo(ctx, nv), b_flux(ctx, nf);
  TypedBuffer<float> b_h(ctx, nv);
  Kernel k_geo(ctx, shaders::Kernel::flow_vertex_geometry, {5, sizeof(GeometryPush), wg});
  Kernel k_flux(ctx, shaders::Kernel::flow_face_flux, {6, sizeof(CountPush), wg});
  Kernel k_upd(ctx, shaders::Kernel::flow_update, {7, sizeof(UpdatePush), wg});
  Recorder rec(ctx);
  std::vector<std::array<float, 4>> host(nv);
  const auto n32 = static_cast<uint32_t>(nv), f32 = static_cast<uint32_t>(nf);
  for (int s = 0; s < p.steps; ++s) {
    const SubstepPlan plan = gho_substep_plan(y, mesh, topo, chi, p);
    r.cfl_limited_steps += plan.limited ? 1 : 0;
    r.substeps += plan.count;
    for (std::size_t i = 0; i < nv; ++i) host[i] = {float(y[i].x()), float(y[i].y()), float(y[i].z()), 0.0f};
    b_pos[0].upload(std::span<const std::array<float, 4>>(host));
    int cur = 0;
    for (int k = 0; k < plan.count; ++k) {
      const Buffer& x = b_pos[cur];
      rec.dispatch(k_geo, {Binding(x), Binding(b_tri), Binding(b_topo), Binding(b_geo), Binding(b_h)},
                   GeometryPush{n32, base[0]}, k_geo.groups_for(nv), "flow_vertex_geometry");
      rec.barrier();
      rec.dispatch(k_flux, {Binding(x), Binding(b_tri), Binding(b_geo), Binding(b_h), Binding(b_info), Binding(b_flux)},
                   CountPush{f32}, k_flux.groups_for(nf), "flow_face_flux");
      rec.barrier();
      rec.dispatch(k_upd,
                   {Binding(x), Binding(b_tri), Binding(b_topo), Binding(b_geo), Binding(b_flux), Binding(b_info),
                    Binding(b_pos[1 - cur])},
                   UpdatePush{n32, float(plan.dt_sub), float(p.tangential), base[0], base[1], base[2]},
                   k_upd.groups_for(nv), "flow_update");
      rec.barrier();
      cur = 1 - cur;
    }
    const Timings tm = rec.submit_and_wait();
    r.kernel_seconds += tm.total_seconds();
    b_pos[cur].download(std::span<std::array<float, 4>>(host));
    for (std::size_t i = 0; i < nv; ++i) y[i] = Eigen::Vector3d(host[i][0], host[i][1], host[i][2]);
    if (p.preserve_volume) r.max_step_volume_drift = std::max(r.max_step_volume_drift, correct_volumes(y, mesh, topo, target));
    ++r.steps;
  }
  for (std::size_t i = 0; i < nv; ++i)
    if (topo.free[i]) mesh.vertices[i] = frame.origin + frame.scale * y[i];
  finish_flow_report(mesh, original, r);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace hewmesh::gpu
