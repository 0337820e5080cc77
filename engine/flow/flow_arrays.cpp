#include <hewmesh/flow/flow_arrays.h>
#include <hewmesh/flow/volume_correction.h>

#include "../core/parallel.h"

#include <algorithm>

namespace hewmesh::flow {

namespace {

// The array order (new index → mesh vertex): within each run of `chunk` consecutive vertices, the fixed
// ones first, then by valence (stable, so neighbours stay close in memory). lavapipe runs each 8-lane
// batch of a gather for as many iterations as its highest-valence lane needs, and the update does little
// for fixed vertices, so batches of equal valence and freedom waste no lanes. chunk 0: identity.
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

// The CSR arrays in one array (vf_offset first), then per corner the other two vertices (j, k) of its
// triangle in cyclic order; sets the bases of vf_corner, vv_offset, vv_neighbor and the (j, k) table.
// Each vertex keeps its corners and neighbours in the same order, so every per-vertex sum runs in the same
// order as without the permutation.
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

}  // namespace

void set_flow_target(FlowArrays& a, const FlowFrame& frame, const std::map<uint16_t, double>& target) {
  for (const auto& [mat, v] : target) a.target[mat] = v / (frame.scale * frame.scale * frame.scale);
}

FlowArrays build_flow_arrays(const SurfaceMesh& mesh, const SurfaceTopology& topo, const std::vector<double>& chi,
                             const FlowFrame& frame, const std::map<uint16_t, double>& target, uint32_t sort_chunk) {
  FlowArrays a;
  const std::size_t nv = mesh.vertices.size(), nf = mesh.triangles.size();
  a.order = batch_order(topo, sort_chunk);
  a.rank.resize(nv);
  for (std::size_t n = 0; n < nv; ++n) a.rank[a.order[n]] = static_cast<uint32_t>(n);
  a.pos.resize(nv);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (std::size_t n = 0; n < nv; ++n) {
    const Eigen::Vector3d y = (mesh.vertices[a.order[n]] - frame.origin) / frame.scale;
    a.pos[n] = {float(y.x()), float(y.y()), float(y.z()), 0.0f};
    lo = lo.cwiseMin(y), hi = hi.cwiseMax(y);
  }
  a.centre = nv > 0 ? Eigen::Vector3d(0.5 * (lo + hi)) : Eigen::Vector3d::Zero();
  a.tri.resize(3 * nf);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) a.tri[3 * f + std::size_t(k)] = a.rank[static_cast<std::size_t>(mesh.triangles[f][k])];
  a.topo = pack_topology(mesh, topo, a.order, a.rank, a.base);
  a.info.resize(nv);
  for (std::size_t n = 0; n < nv; ++n) a.info[n] = {float(chi[a.order[n]]), topo.free[a.order[n]] ? 1.0f : 0.0f};
  set_flow_target(a, frame, target);
  std::map<uint16_t, uint32_t> mat_slot;
  for (const auto& [mat, v] : a.target) mat_slot[mat] = static_cast<uint32_t>(a.materials.size()), a.materials.push_back(mat);
  const auto n_mat = static_cast<uint32_t>(a.materials.size());
  a.n_slots = n_mat + static_cast<uint32_t>(topo.patch_pairs.size());
  auto slot_of = [&](uint16_t m) { return m == 0 || !mat_slot.count(m) ? ~0u : mat_slot.at(m); };
  a.face_slot.resize(nf);
  for (std::size_t f = 0; f < nf; ++f) a.face_slot[f] = {slot_of(mesh.materials[f][0]), slot_of(mesh.materials[f][1])};
  a.vertex_slot.assign(nv, ~0u);
  for (std::size_t n = 0; n < nv; ++n)
    if (topo.free[a.order[n]]) a.vertex_slot[n] = n_mat + static_cast<uint32_t>(topo.patch[a.order[n]]);
  a.face_chi.resize(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    const auto& t = mesh.triangles[f];
    a.face_chi[f] = float((chi[static_cast<std::size_t>(t[0])] + chi[static_cast<std::size_t>(t[1])] + chi[static_cast<std::size_t>(t[2])]) / 3.0);
  }
  return a;
}

std::vector<double> slot_sums(const FlowArrays& a, const std::vector<std::array<float, 4>>& pos,
                              const std::vector<std::array<float, 4>>& geo) {
  using Sums = std::vector<double>;
  const double c[3] = {a.centre.x(), a.centre.y(), a.centre.z()};
  auto volume = [&](std::size_t f) {  // of (centre, a, b, c), in double
    double q[3][3];
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) q[k][d] = double(pos[a.tri[3 * f + std::size_t(k)]][std::size_t(d)]) - c[d];
    return (q[0][0] * (q[1][1] * q[2][2] - q[1][2] * q[2][1]) - q[0][1] * (q[1][0] * q[2][2] - q[1][2] * q[2][0]) +
            q[0][2] * (q[1][0] * q[2][1] - q[1][1] * q[2][0])) /
           6.0;
  };
  const uint32_t n_slots = a.n_slots;
  // Partial sums per fixed chunk, added in chunk order: the same bits for any thread count and schedule
  // (a tbb::parallel_reduce joins its partials in an order that depends on the scheduling).
  Sums total(n_slots, 0.0);
  const std::size_t nf = a.face_slot.size(), nv = a.vertex_slot.size();
  core::detail::for_fixed_chunks<Sums>(
      std::max(nf, nv), 16384,
      [&](std::size_t b, std::size_t e, Sums& acc) {
        acc.assign(n_slots, 0.0);
        for (std::size_t f = b; f < std::min(e, nf); ++f) {
          const double vol = volume(f);
          if (a.face_slot[f][0] < n_slots) acc[a.face_slot[f][0]] += vol;
          if (a.face_slot[f][1] < n_slots) acc[a.face_slot[f][1]] -= vol;
        }
        for (std::size_t i = b; i < std::min(e, nv); ++i)
          if (a.vertex_slot[i] < n_slots) acc[a.vertex_slot[i]] += double(geo[i][3]);
      },
      [&](const Sums& acc) {
        for (std::size_t k = 0; k < n_slots; ++k) total[k] += acc[k];
      });
  return total;
}

std::vector<float> flow_volume_offsets(const FlowArrays& a, const std::vector<double>& sums, double& worst,
                                       const std::vector<std::array<uint16_t, 2>>& patch_pairs) {
  const std::size_t n_mat = a.materials.size();
  std::map<uint16_t, double> now;
  for (std::size_t k = 0; k < n_mat; ++k) now[a.materials[k]] = sums[k];
  const std::vector<double> G(sums.begin() + std::ptrdiff_t(n_mat), sums.end());
  const std::vector<double> offs = core::volume_offsets(a.target, now, G, patch_pairs, &worst);
  std::vector<float> offset(std::max<std::size_t>(a.n_slots, 1), 0.0f);
  for (std::size_t k = 0; k < offs.size(); ++k) offset[n_mat + k] = float(offs[k]);
  return offset;
}

void write_back_positions(const FlowArrays& a, const SurfaceTopology& topo, const FlowFrame& frame,
                          const std::vector<std::array<float, 4>>& pos, SurfaceMesh& mesh) {
  for (std::size_t n = 0; n < a.order.size(); ++n)
    if (topo.free[a.order[n]])
      mesh.vertices[a.order[n]] = frame.origin + frame.scale * Eigen::Vector3d(pos[n][0], pos[n][1], pos[n][2]);
}

}  // namespace hewmesh::flow
