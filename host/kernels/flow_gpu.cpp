#include <hewmesh/flow/volume_correction.h>
#include <hewmesh/gpu/buffer.h>
#include <hewmesh/gpu/flow_gpu.h>
#include <hewmesh/gpu/kernel.h>
#include <hewmesh/gpu/submit.h>
#include <hewmesh/shaders/registry.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <chrono>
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

// The device's vertex order (new index → mesh vertex): within each run of `chunk` consecutive vertices,
// the fixed ones first, then by valence (stable, so neighbours stay close in memory). lavapipe runs each
// 8-lane batch of a gather for as many iterations as its highest-valence lane needs, and the update does
// little for fixed vertices, so batches of equal valence and freedom waste no lanes. chunk 0: identity.
std::vector<uint32_t> batch_order(const SurfaceTopology& t, uint32_t chunk) {
  const std::size_t nv = t.free.size();
  std::vector<uint32_t> order(nv);
  for (std::size_t i = 0; i < nv; ++i) order[i] = static_cast<uint32_t>(i);
  if (chunk == 0) return order;
  auto key = [&](uint32_t i) { return std::pair<int, int32_t>(t.free[i], t.vf_offset[i + 1] - t.vf_offset[i]); };
  for (std::size_t b = 0; b < nv; b += chunk)
    std::stable_sort(order.begin() + std::ptrdiff_t(b), order.begin() + std::ptrdiff_t(std::min<std::size_t>(nv, b + chunk)),
                     [&](uint32_t a, uint32_t c) { return key(a) < key(c); });
  return order;
}

// The CSR arrays in one buffer (vf_offset first), then per corner the other two vertices (j, k) of its
// triangle in cyclic order; returns the bases of vf_corner, vv_offset, vv_neighbor and the (j, k) table.
// Vertex n of the device is mesh vertex order[n] (rank is the inverse); each vertex keeps its corners and
// neighbours in the same order, so every per-vertex sum runs in the same order as without the permutation.
std::vector<uint32_t> pack_topology(const SurfaceMesh& m, const SurfaceTopology& t, const std::vector<uint32_t>& order,
                                    const std::vector<uint32_t>& rank, std::array<uint32_t, 4>& base) {
  const std::size_t nv = order.size();
  std::vector<uint32_t> out;
  out.reserve(2 * (nv + 1) + 3 * t.vf_corner.size() + t.vv_neighbor.size());
  auto csr = [&](const std::vector<int32_t>& offset) {  // offsets of the permuted lists
    out.push_back(0);
    for (std::size_t n = 0; n < nv; ++n) out.push_back(out.back() + uint32_t(offset[order[n] + 1] - offset[order[n]]));
  };
  csr(t.vf_offset);
  base[0] = static_cast<uint32_t>(out.size());
  for (std::size_t n = 0; n < nv; ++n)
    for (int32_t k = t.vf_offset[order[n]]; k < t.vf_offset[order[n] + 1]; ++k) out.push_back(uint32_t(t.vf_corner[std::size_t(k)]));
  base[1] = static_cast<uint32_t>(out.size());
  csr(t.vv_offset);
  base[2] = static_cast<uint32_t>(out.size());
  for (std::size_t n = 0; n < nv; ++n)
    for (int32_t k = t.vv_offset[order[n]]; k < t.vv_offset[order[n] + 1]; ++k) out.push_back(rank[std::size_t(t.vv_neighbor[std::size_t(k)])]);
  base[3] = static_cast<uint32_t>(out.size());
  for (std::size_t n = 0; n < nv; ++n)
    for (int32_t k = t.vf_offset[order[n]]; k < t.vf_offset[order[n] + 1]; ++k) {
      const int32_t fc = t.vf_corner[std::size_t(k)];
      const auto& tri = m.triangles[static_cast<std::size_t>(fc / 3)];
      const int c = fc % 3;
      out.push_back(rank[static_cast<std::size_t>(tri[(c + 1) % 3])]);
      out.push_back(rank[static_cast<std::size_t>(tri[(c + 2) % 3])]);
    }
  return out;
}

// The volume-correction inputs from the device's positions and vertex pass, in double (CPU reference:
// material_volumes and the patch masses in correct_volumes): per slot, the signed volumes of the faces
// about `centre` (+ for the inside material, − for the outside one; ~0u is background) and the masses of
// the free vertices of each patch. Summing on the host costs two copies of the vertex buffers per step
// and is cheaper than a reduction into per-slot sums on lavapipe (measured: that pass took longer than
// the vertex pass itself), and exact in double.
std::vector<double> slot_sums(const std::vector<std::array<float, 4>>& pos, const std::vector<std::array<float, 4>>& geo,
                              const std::vector<uint32_t>& tri, const std::vector<std::array<uint32_t, 2>>& face_slot,
                              const std::vector<uint32_t>& vertex_slot, const Eigen::Vector3d& centre, uint32_t n_slots) {
  using Sums = std::vector<double>;
  const double c[3] = {centre.x(), centre.y(), centre.z()};
  auto volume = [&](std::size_t f) {  // of (centre, a, b, c), in double
    double q[3][3];
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) q[k][d] = double(pos[tri[3 * f + std::size_t(k)]][std::size_t(d)]) - c[d];
    return (q[0][0] * (q[1][1] * q[2][2] - q[1][2] * q[2][1]) - q[0][1] * (q[1][0] * q[2][2] - q[1][2] * q[2][0]) +
            q[0][2] * (q[1][0] * q[2][1] - q[1][1] * q[2][0])) /
           6.0;
  };
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, std::max(face_slot.size(), vertex_slot.size()), 16384), Sums(n_slots, 0.0),
      [&](const tbb::blocked_range<std::size_t>& r, Sums acc) {
        for (std::size_t f = r.begin(); f < std::min(r.end(), face_slot.size()); ++f) {
          const double vol = volume(f);
          if (face_slot[f][0] < n_slots) acc[face_slot[f][0]] += vol;
          if (face_slot[f][1] < n_slots) acc[face_slot[f][1]] -= vol;
        }
        for (std::size_t i = r.begin(); i < std::min(r.end(), vertex_slot.size()); ++i)
          if (vertex_slot[i] < n_slots) acc[vertex_slot[i]] += double(geo[i][3]);
        return acc;
      },
      [](Sums a, const Sums& b) {
        for (std::size_t k = 0; k < a.size(); ++k) a[k] += b[k];
        return a;
      });
}

}  // namespace

GhoFlowReport smooth_surface_gpu(Context& ctx, SurfaceMesh& mesh, const GhoFlowParams& p, uint32_t wg, uint32_t sort_chunk) {
  if (p.flow == FlowKind::Laplace || p.flow == FlowKind::None) {
    GhoFlowReport r = smooth_surface(mesh, p);
    r.device = "cpu (" + std::string(to_string(p.flow)) + " has no GPU kernel)";
    return r;
  }
  const auto t0 = std::chrono::steady_clock::now();
  if (p.steps < 0 || !(p.dt > 0) || !(p.cfl_safety > 0)) fail(ErrorKind::InvalidInput, "smooth: steps must be ≥ 0 and dt, cfl_safety > 0");
  if (wg < 16 || (wg & (wg - 1)) != 0)
    fail(ErrorKind::InvalidInput, "smooth_surface_gpu: the workgroup size must be a power of two, at least 16");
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
  std::map<uint16_t, double> target;
  for (const auto& [mat, v] : r.volume_before) target[mat] = v / (frame.scale * frame.scale * frame.scale);
  const std::vector<double> chi = flow_weights(mesh, topo, p, &r);
  r.setup_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (nv == 0 || nf == 0 || p.steps == 0) {
    finish_flow_report(mesh, original, r);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
  }

  // Host arrays, uploaded once: positions (flow frame, float), triangles, CSR, χ/free, and the slots of
  // the volume sums (materials of `target`, then interface patches).
  // Device arrays are in batch_order: device vertex n is mesh vertex order[n], mesh vertex i is rank[i].
  const std::vector<uint32_t> order = batch_order(topo, sort_chunk);
  std::vector<uint32_t> rank(nv);
  for (std::size_t n = 0; n < nv; ++n) rank[order[n]] = static_cast<uint32_t>(n);
  std::vector<std::array<float, 4>> host(nv);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (std::size_t n = 0; n < nv; ++n) {
    const Eigen::Vector3d y = (mesh.vertices[order[n]] - frame.origin) / frame.scale;
    host[n] = {float(y.x()), float(y.y()), float(y.z()), 0.0f};
    lo = lo.cwiseMin(y), hi = hi.cwiseMax(y);
  }
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  std::vector<uint32_t> tri(3 * nf);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) tri[3 * f + k] = rank[static_cast<std::size_t>(mesh.triangles[f][k])];
  std::vector<std::array<float, 2>> info(nv);
  for (std::size_t n = 0; n < nv; ++n) info[n] = {float(chi[order[n]]), topo.free[order[n]] ? 1.0f : 0.0f};
  std::vector<uint16_t> mats;
  std::map<uint16_t, uint32_t> mat_slot;
  for (const auto& [mat, v] : target) mat_slot[mat] = static_cast<uint32_t>(mats.size()), mats.push_back(mat);
  const auto n_mat = static_cast<uint32_t>(mats.size());
  const auto n_slots = n_mat + static_cast<uint32_t>(topo.patch_pairs.size());
  auto slot_of = [&](uint16_t m) { return m == 0 || !mat_slot.count(m) ? ~0u : mat_slot.at(m); };
  std::vector<std::array<uint32_t, 2>> face_slot(nf);
  for (std::size_t f = 0; f < nf; ++f) face_slot[f] = {slot_of(mesh.materials[f][0]), slot_of(mesh.materials[f][1])};
  std::vector<uint32_t> vertex_slot(nv, ~0u);
  for (std::size_t n = 0; n < nv; ++n)
    if (topo.free[order[n]]) vertex_slot[n] = n_mat + static_cast<uint32_t>(topo.patch[order[n]]);
  std::vector<float> face_chi(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    const auto& t = mesh.triangles[f];
    face_chi[f] = float((chi[static_cast<std::size_t>(t[0])] + chi[static_cast<std::size_t>(t[1])] + chi[static_cast<std::size_t>(t[2])]) / 3.0);
  }
  std::array<uint32_t, 4> base{};
  auto b_tri = upload(ctx, tri);
  auto b_topo = upload(ctx, pack_topology(mesh, topo, order, rank, base));
  auto b_info = upload(ctx, info);
  auto b_face_chi = upload(ctx, face_chi);
  auto b_vertex_slot = upload(ctx, vertex_slot);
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
    const SubstepPlan plan = substep_plan_for_rate(planning_rate, p);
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
      const std::vector<double> sums = slot_sums(host, geo_host, tri, face_slot, vertex_slot, centre, n_slots);
      std::map<uint16_t, double> now;
      for (uint32_t k = 0; k < n_mat; ++k) now[mats[k]] = sums[k];
      const std::vector<double> G(sums.begin() + n_mat, sums.end());
      double worst = 0;
      const std::vector<double> offs = volume_offsets(target, now, G, topo.patch_pairs, &worst);
      r.max_step_volume_drift = std::max(r.max_step_volume_drift, worst);
      for (std::size_t k = 0; k < offs.size(); ++k) offset[n_mat + k] = float(offs[k]);
      b_offset.upload(std::span<const float>(offset));
      pending_correction = true;
    }
    ++r.steps;
  }
  if (pending_correction) {
    correction();
    submit();
  }
  b_pos[cur].download(std::span<std::array<float, 4>>(host));
  for (std::size_t n = 0; n < nv; ++n)
    if (topo.free[order[n]]) mesh.vertices[order[n]] = frame.origin + frame.scale * Eigen::Vector3d(host[n][0], host[n][1], host[n][2]);
  finish_flow_report(mesh, original, r);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace hewmesh::gpu
