#include <hewmesh/flow/flow_arrays.h>
#include <hewmesh/gpu/buffer.h>
#include <hewmesh/gpu/flow_gpu.h>
#include <hewmesh/gpu/kernel.h>
#include <hewmesh/gpu/submit.h>
#include <hewmesh/shaders/registry.h>
#include <hewmesh/core/progress_meter.h>
#include <hewmesh/core/stopwatch.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <vector>

namespace hewmesh::gpu {

namespace {

struct GeometryPush {
  uint32_t n, vf_corner, vf_jk;
};
struct RatePush {
  uint32_t n, vf_corner, vv_offset, vv_neighbor, corner_rate;
};
struct CountPush {
  uint32_t n;
};
struct FluxPush {
  uint32_t n, rates;
};
struct UpdatePush {
  uint32_t n;
  float dt;
  float tangential;
  uint32_t vf_corner, vv_offset, vv_neighbor;
  float rate_cap;
  uint32_t first;
  uint32_t corner_rate;
  uint32_t vf_jk;
};

template <class T>
TypedBuffer<T> upload(Context& ctx, const std::vector<T>& v) {
  TypedBuffer<T> b(ctx, v.size());
  if (!v.empty()) b.upload(std::span<const T>(v));
  return b;
}

}  // namespace

flow::GhoFlowReport smooth_surface_gpu(Context& ctx, SurfaceMesh& mesh, const flow::GhoFlowParams& p, uint32_t wg, uint32_t sort_chunk,
                                       const Progress& progress) {
  if (p.flow == flow::FlowKind::Laplace || p.flow == flow::FlowKind::None) {
    flow::GhoFlowReport r = flow::smooth_surface(mesh, p, progress);
    r.device = "cpu (" + std::string(to_string(p.flow)) + " has no GPU kernel)";
    return r;
  }
  const core::Stopwatch t0;
  core::ProgressMeter meter(progress);
  if (p.steps < 0 || !(p.dt > 0) || !(p.cfl_safety > 0)) fail(ErrorKind::InvalidInput, "smooth: steps must be ≥ 0 and dt, cfl_safety > 0");
  if (wg < 16 || (wg & (wg - 1)) != 0)
    fail(ErrorKind::InvalidInput, "smooth_surface_gpu: the workgroup size must be a power of two, at least 16");
  flow::GhoFlowReport r;
  r.flow = p.flow;
  r.device = ctx.info().name;
  const flow::SurfaceTopology topo = flow::build_surface_topology(mesh);
  meter.check_cancelled();
  r.free_vertices = topo.free_count();
  r.fixed_vertices = mesh.vertices.size() - r.free_vertices;
  r.volume_before = material_volumes(mesh);
  const std::vector<Eigen::Vector3d> original = mesh.vertices;
  const flow::FlowFrame frame = flow::flow_frame(mesh);
  const std::size_t nv = mesh.vertices.size(), nf = mesh.triangles.size();
  const std::vector<double> chi = flow::flow_weights(mesh, topo, p, &r);
  meter.check_cancelled();
  r.setup_seconds = t0.seconds();
  if (nv == 0 || nf == 0 || p.steps == 0) {
    flow::finish_flow_report(mesh, original, r);
    r.seconds = t0.seconds();
    return r;
  }

  // Host arrays (flow_arrays.h), uploaded once: positions (flow frame, float), triangles, CSR, χ/free,
  // and the slots of the volume sums (materials, then interface patches).
  flow::FlowArrays arr = flow::build_flow_arrays(mesh, topo, chi, frame, r.volume_before, sort_chunk);
  std::vector<std::array<float, 4>>& host = arr.pos;
  const uint32_t n_slots = arr.n_slots;
  const std::array<uint32_t, 4> base = arr.base;
  auto b_tri = upload(ctx, arr.tri);
  auto b_topo = upload(ctx, arr.topo);
  auto b_info = upload(ctx, arr.info);
  auto b_face_chi = upload(ctx, arr.face_chi);
  auto b_vertex_slot = upload(ctx, arr.vertex_slot);
  std::array<TypedBuffer<std::array<float, 4>>, 2> b_pos{TypedBuffer<std::array<float, 4>>(ctx, nv),
                                                        TypedBuffer<std::array<float, 4>>(ctx, nv)};
  b_pos[0].upload(std::span<const std::array<float, 4>>(host));
  TypedBuffer<std::array<float, 4>> b_geo(ctx, nv);
  TypedBuffer<float> b_faceq(ctx, 6 * nf);  // per corner: 3F box terms, then 3F rate terms
  TypedBuffer<std::array<float, 2>> b_curv(ctx, nv);
  TypedBuffer<std::array<float, 4>> b_centroid(ctx, nv);  // the vertex pass's fan centroids (tangential term)
  // Per-vertex rate bounds (float bits), then their maximum at index nv.
  TypedBuffer<uint32_t> b_rate(ctx, nv + 1);
  const VkDeviceSize max_offset = VkDeviceSize(nv) * sizeof(uint32_t);
  Kernel k_geo(ctx, shaders::Kernel::flow_vertex_geometry, {5, sizeof(GeometryPush), wg});
  Kernel k_flux(ctx, shaders::Kernel::flow_face_flux, {6, sizeof(FluxPush), wg});
  Kernel k_rate(ctx, shaders::Kernel::flow_rate, {6, sizeof(RatePush), wg});
  Kernel k_upd(ctx, shaders::Kernel::flow_update, {9, sizeof(UpdatePush), wg});
  Kernel k_corr(ctx, shaders::Kernel::flow_correct, {4, sizeof(CountPush), wg});
  TypedBuffer<float> b_offset(ctx, std::max(n_slots, 1u));
  std::vector<float> offset(b_offset.count(), 0.0f);
  std::vector<std::array<float, 4>> geo_host(nv);
  const auto n32 = static_cast<uint32_t>(nv), f32 = static_cast<uint32_t>(nf);
  Recorder rec(ctx);
  auto submit = [&]() {
    const Timings tm = rec.submit_and_wait();
    r.kernel_seconds += tm.total_seconds();
    for (const auto& d : tm.dispatches) r.kernel_breakdown[d.label] += d.seconds;
  };
  auto read_rate = [&]() {
    uint32_t bits = 0;
    b_rate.download(std::span<uint32_t>(&bits, 1), nv);
    float rate_f = 0;
    std::memcpy(&rate_f, &bits, sizeof(float));
    return double(rate_f);
  };
  int cur = 0;
  bool pending_correction = false;
  auto geometry = [&](const Buffer& x) {
    rec.dispatch(k_geo, {Binding(x), Binding(b_topo), Binding(b_geo), Binding(b_curv), Binding(b_centroid)}, GeometryPush{n32, base[0], base[3]},
                 k_geo.groups_for(nv), "flow_vertex_geometry");
    rec.barrier();
  };
  auto geometry_and_flux = [&](const Buffer& x, bool rates) {
    geometry(x);
    rec.dispatch(k_flux, {Binding(x), Binding(b_tri), Binding(b_geo), Binding(b_curv), Binding(b_face_chi), Binding(b_faceq)},
                 FluxPush{f32, rates ? 1u : 0u}, k_flux.groups_for(nf), "flow_face_flux");
    rec.barrier();
  };
  auto correction = [&]() {
    rec.dispatch(k_corr, {Binding(b_pos[cur]), Binding(b_geo), Binding(b_vertex_slot), Binding(b_offset)}, CountPush{n32},
                 k_corr.groups_for(nv), "flow_correct");
    rec.barrier();
  };
  // The rate bound of the input plans the first step; each step's first update evaluates the bounds
  // again (flow_update, first = 1) and their maximum plans the next step (as smooth_surface does).
  geometry_and_flux(b_pos[0], true);
  rec.fill(b_rate, 0u, max_offset, sizeof(uint32_t));
  rec.barrier();
  rec.dispatch(k_rate,
               {Binding(b_topo), Binding(b_geo), Binding(b_curv), Binding(b_faceq), Binding(b_info), Binding(b_rate)},
               RatePush{n32, base[0], base[1], base[2], 3 * f32}, k_rate.groups_for(nv), "flow_rate");
  submit();
  double planning_rate = read_rate();
  // One submission per step: [correction of the previous step, sub-steps, vertex pass]; the host then
  // reads the rate bound, the positions and the vertex pass, sums the volumes and patch masses in double
  // (slot_sums), solves the tiny correction system (volume_offsets) and uploads one offset per patch.
  for (int s = 0; s < p.steps; ++s) {
    meter.check_cancelled();  // between submissions: nothing is recorded
    const flow::SubstepPlan plan = flow::substep_plan_for_rate(planning_rate, p);
    r.cfl_limited_steps += plan.limited ? 1 : 0;
    r.substeps += plan.count;
    if (pending_correction) correction();
    rec.fill(b_rate, 0u, max_offset, sizeof(uint32_t));
    rec.barrier();
    for (int k = 0; k < plan.count; ++k) {
      geometry_and_flux(b_pos[cur], k == 0);  // only the first update reads the rate terms
      rec.dispatch(k_upd,
                   {Binding(b_pos[cur]), Binding(b_topo), Binding(b_geo), Binding(b_curv), Binding(b_faceq), Binding(b_info),
                    Binding(b_pos[1 - cur]), Binding(b_rate), Binding(b_centroid)},
                   UpdatePush{n32, float(plan.dt_sub), float(p.tangential), base[0], base[1], base[2], float(plan.rate_cap),
                              k == 0 ? 1u : 0u, 3 * f32, base[3]},
                   k_upd.groups_for(nv), "flow_update");
      rec.barrier();
      cur = 1 - cur;
    }
    // The correction uses the last sub-step's vertex pass (b_geo, at that sub-step's start), as
    // correct_volumes does with given geometry: no vertex pass of its own.
    submit();
    planning_rate = read_rate();
    if (p.preserve_volume) {
      b_pos[cur].download(std::span<std::array<float, 4>>(host));
      b_geo.download(std::span<std::array<float, 4>>(geo_host));
      double worst = 0;
      if (!p.target_volumes.empty()) flow::set_flow_target(arr, frame, flow::flow_volume_target(p, r.volume_before, s + 1));
      offset = flow::flow_volume_offsets(arr, flow::slot_sums(arr, host, geo_host), worst, topo.patch_pairs);
      r.max_step_volume_drift = std::max(r.max_step_volume_drift, worst);
      b_offset.upload(std::span<const float>(offset));
      pending_correction = true;
    }
    ++r.steps;
    if (meter.reporting()) meter.report(double(r.steps) / p.steps, "step " + std::to_string(r.steps) + " of " + std::to_string(p.steps));
  }
  if (pending_correction) {
    correction();
    submit();
  }
  b_pos[cur].download(std::span<std::array<float, 4>>(host));
  flow::write_back_positions(arr, topo, frame, host, mesh);
  flow::finish_features(mesh, topo, p, flow::flow_final_volumes(p, r.volume_before), r);
  flow::finish_flow_report(mesh, original, r);
  r.seconds = t0.seconds();
  return r;
}

}  // namespace hewmesh::gpu
