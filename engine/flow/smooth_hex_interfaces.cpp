#include <hewmesh/flow/gho_kernels.h>
#include <hewmesh/flow/smooth_hex_interfaces.h>
#include <hewmesh/core/label_volumes.h>
#include <hewmesh/quality/optimize_hex.h>
#include <hewmesh/flow/volume_correction.h>
#include <hewmesh/core/hex_quality.h>
#include <hewmesh/core/material_volumes.h>
#include <hewmesh/core/progress_meter.h>
#include <hewmesh/core/stopwatch.h>

#include <hewmesh/core/face_matching.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <map>
#include <unordered_map>

namespace hewmesh::flow {

using Eigen::Vector3d;

InterfaceSurface extract_hex_interfaces(const HexMesh& m) {
  InterfaceSurface out;
  std::vector<int32_t> index(m.vertices.size(), -1);
  auto vertex = [&](int32_t v) {
    int32_t& id = index[static_cast<std::size_t>(v)];
    if (id < 0) {
      id = static_cast<int32_t>(out.tet_vertex.size());
      out.tet_vertex.push_back(v);
      out.surface.vertices.push_back(m.vertices[static_cast<std::size_t>(v)]);
    }
    return id;
  };
  auto face_of = [&](int64_t id) {
    const auto h = static_cast<std::size_t>(id / 6);
    const auto& lf = kHexFaces[static_cast<std::size_t>(id % 6)];
    return std::array<int32_t, 4>{m.hexes[h][lf[0]], m.hexes[h][lf[1]], m.hexes[h][lf[2]], m.hexes[h][lf[3]]};
  };
  core::match_faces<4>(m.vertices.size(), m.hexes, kHexFaces, [&](int64_t first, int64_t second) {
    const uint16_t mat = m.materials[static_cast<std::size_t>(first / 6)];
    std::array<int32_t, 4> f;
    std::array<uint16_t, 2> pair;
    if (second < 0) {
      if (mat == 0) return;
      f = face_of(first), pair = {mat, 0};
    } else {
      const uint16_t other = m.materials[static_cast<std::size_t>(second / 6)];
      if (mat == other) return;
      f = face_of(mat > other ? first : second);
      pair = {std::max(mat, other), std::min(mat, other)};
    }
    const int32_t a = vertex(f[0]), b = vertex(f[1]), c = vertex(f[2]), d = vertex(f[3]);
    out.surface.triangles.push_back({a, b, c});
    out.surface.triangles.push_back({a, c, d});
    out.surface.materials.push_back(pair);
    out.surface.materials.push_back(pair);
  });
  return out;
}

namespace {

double min_jacobian(const HexMesh& m, std::size_t h) { return core::hex_min_jacobian(core::hex_points(m, h)); }

struct HexAdjacency {
  std::vector<std::vector<int32_t>> hexes, neighbours;
};

HexAdjacency hex_adjacency(const HexMesh& m) {
  HexAdjacency a;
  a.hexes.resize(m.vertices.size());
  a.neighbours.resize(m.vertices.size());
  for (std::size_t h = 0; h < m.hexes.size(); ++h) {
    for (int32_t v : m.hexes[h]) a.hexes[static_cast<std::size_t>(v)].push_back(static_cast<int32_t>(h));
    for (const auto& e : kHexEdges) {
      a.neighbours[static_cast<std::size_t>(m.hexes[h][e[0]])].push_back(m.hexes[h][e[1]]);
      a.neighbours[static_cast<std::size_t>(m.hexes[h][e[1]])].push_back(m.hexes[h][e[0]]);
    }
  }
  for (auto& n : a.neighbours) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }
  return a;
}

bool acceptable(HexMesh& m, const HexAdjacency& a, std::size_t i, const Vector3d& p, const std::vector<double>& floor) {
  const Vector3d old = m.vertices[i];
  m.vertices[i] = p;
  bool ok = true;
  for (int32_t h : a.hexes[i]) ok = ok && min_jacobian(m, static_cast<std::size_t>(h)) > floor[static_cast<std::size_t>(h)];
  m.vertices[i] = old;
  return ok;
}


// After the pull-back, restore each material's hex volume (the pull-back is not volume preserving:
// thin pillowed layers pull many surface vertices back) by the same minimum-norm normal offset per
// interface patch as correct_volumes, on the hex volumes, moving only free surface vertices; a vertex
// moves only if its hexes stay positive. A few Newton rounds; returns the vertices moved.
// The corner quality the gated move keeps (quality::move_towards): min(scaled Jacobian, 3 / condition).
double corner_quality(const HexMesh& m, std::size_t h) {
  const core::HexPoints x = core::hex_points(m, h);
  return std::min(core::hex_scaled_jacobian(x), 3.0 / core::hex_condition(x));
}

// min_quality > 0: a move is also kept only if no hex's corner quality min(SJ, 3/κ) ends below min(its
// value before the move, min_quality) (the gated move's gate, instead of the relaxation's Jacobian floor alone).
std::size_t restore_hex_volumes(HexMesh& m, const HexAdjacency& a, const InterfaceSurface& s,
                                const std::map<uint16_t, double>& target, const std::vector<double>& floor0,
                                double min_quality = 0) {
  const SurfaceTopology topo = build_surface_topology(s.surface);
  if (topo.patch_pairs.empty()) return 0;
  std::map<uint16_t, double> goal;
  for (const auto& [mat, v] : target)
    if (mat != 0) goal[mat] = v;
  // As in the relaxation: no hex may end below min(its value now, min_volume_fraction × its input value).
  std::vector<double> floor(m.hexes.size(), 0.0);
  std::size_t moved = 0;
  std::vector<Vector3d> x(s.tet_vertex.size());
  for (int round = 0; round < 4; ++round) {
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = m.vertices[static_cast<std::size_t>(s.tet_vertex[i])];
    const std::vector<GhoVertexGeometry> geo = gho_vertex_pass(x, s.surface, topo);
    std::vector<double> G(topo.patch_pairs.size(), 0.0);
    for (std::size_t i = 0; i < x.size(); ++i)
      if (topo.free[i]) G[static_cast<std::size_t>(topo.patch[i])] += geo[i].mass;
    double worst = 0;
    const std::vector<double> off = core::volume_offsets(goal, core::hex_material_volume_map(m), G, topo.patch_pairs, &worst);
    if (worst < 1e-6) break;
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (!topo.free[i]) continue;
      const auto v = static_cast<std::size_t>(s.tet_vertex[i]);
      const Vector3d p = x[i] + off[static_cast<std::size_t>(topo.patch[i])] * geo[i].normal;
      for (int32_t h : a.hexes[v])
        floor[static_cast<std::size_t>(h)] =
            std::max(0.0, std::min(min_jacobian(m, static_cast<std::size_t>(h)), floor0[static_cast<std::size_t>(h)]));
      if (!acceptable(m, a, v, p, floor)) continue;
      if (min_quality > 0) {
        const Vector3d old = m.vertices[v];
        std::vector<double> before;
        for (int32_t h : a.hexes[v]) before.push_back(corner_quality(m, static_cast<std::size_t>(h)));
        m.vertices[v] = p;
        bool ok = true;
        for (std::size_t k = 0; k < a.hexes[v].size() && ok; ++k)
          ok = corner_quality(m, static_cast<std::size_t>(a.hexes[v][k])) >= std::min(before[k], min_quality);
        m.vertices[v] = old;
        if (!ok) continue;
      }
      m.vertices[v] = p, ++moved;
    }
  }
  return moved;
}
}  // namespace

double surface_mean_angle(const SurfaceMesh& s) {
  const auto& x = s.vertices;
  std::vector<Vector3d> n(s.triangles.size());
  std::vector<std::pair<uint64_t, uint32_t>> edges;  // (edge key, triangle)
  edges.reserve(3 * s.triangles.size());
  for (std::size_t t = 0; t < n.size(); ++t) {
    const auto& f = s.triangles[t];
    const Vector3d& a = x[static_cast<std::size_t>(f[0])];
    n[t] = (x[static_cast<std::size_t>(f[1])] - a).cross(x[static_cast<std::size_t>(f[2])] - a).normalized();
    for (int k = 0; k < 3; ++k) {
      const auto u = static_cast<uint64_t>(f[static_cast<std::size_t>(k)]), w = static_cast<uint64_t>(f[static_cast<std::size_t>((k + 1) % 3)]);
      edges.emplace_back(std::min(u, w) << 32 | std::max(u, w), static_cast<uint32_t>(t));
    }
  }
  std::sort(edges.begin(), edges.end());
  double sum = 0;
  int64_t count = 0;
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j].first == edges[i].first) ++j;
    if (j - i == 2) {
      const uint32_t t0 = edges[i].second, t1 = edges[i + 1].second;
      if (s.materials[t0] == s.materials[t1]) {
        sum += std::acos(std::clamp(n[t0].dot(n[t1]), -1.0, 1.0));
        ++count;
      }
    }
    i = j;
  }
  return count ? sum / double(count) * 180.0 / 3.14159265358979323846 : 0.0;
}

void hex_flow_targets(const HexMesh& m, const GhoFlowParams& p, const SurfaceFlowFn& flow, std::vector<Vector3d>& targets,
                      HexFlowTargetsReport* report, const Progress& progress) {
  InterfaceSurface s = extract_hex_interfaces(m);
  HexFlowTargetsReport r;
  if (report) r.angle_before = surface_mean_angle(s.surface);
  r.surface = flow(s.surface, p, progress);
  if (report) r.angle_after = surface_mean_angle(s.surface);
  for (std::size_t i = 0; i < s.tet_vertex.size(); ++i) {
    const auto v = static_cast<std::size_t>(s.tet_vertex[i]);
    if (v < targets.size()) targets[v] = s.surface.vertices[i];
  }
  if (report) *report = std::move(r);
}

HexMesh mesh_hex_smoothed(const LabelVolume& labels, mesh::MeshHexParams params, const SmoothHexInterfacesParams& smooth,
                          const SurfaceFlowFn& flow, mesh::MeshHexReport* mesh_report, SmoothHexInterfacesReport* smooth_report,
                          const Progress& progress) {
  const core::Stopwatch t0;
  core::ProgressMeter meter(progress);
  SmoothHexInterfacesReport r;
  HexFlowTargetsReport fr;
  if (smooth.flow.flow != FlowKind::None) {
    params.interface_targets = [&](const HexMesh& pillowed, std::vector<Vector3d>& targets, const Progress& pr) {
      r.volume_before = core::hex_material_volume_map(pillowed);
      hex_flow_targets(pillowed, smooth.flow, flow, targets, &fr, pr);
    };
    if (params.move_rounds <= 1) params.move_rounds = 4;
    // The smoothed interfaces leave many more hexes below 0.4 than the mass-centre move; optimising only
    // those below 0.35 costs half as much for the same worst quality.
    params.optimization.target = std::min(params.optimization.target, 0.35);
  }
  mesh::MeshHexReport mr;
  HexMesh m = mesh::mesh_hex(labels, params, &mr, meter.part(0, 0.97));
  // The repair of non-manifold voxels (under the head's contact rules, thin layers lose voxels it cannot
  // give back), the gated move and the optimisation each change the materials' volumes a little: they are
  // restored to the voxels' under the quality gate.
  const bool keeps_volume = smooth.flow.flow == FlowKind::Gho || smooth.flow.flow == FlowKind::GhoIso;
  if (keeps_volume && smooth.flow.preserve_volume && smooth.restore_voxel_volumes) {
    meter.check_cancelled();
    const core::LabelVolumes voxels = core::label_volumes(labels);
    std::map<uint16_t, double> target;
    // The flow's targets where it has them (volumes of labels finer than the grid), else the voxels'.
    for (const auto& [mat, v] : core::hex_material_volume_map(m))
      if (mat != 0 && voxels.count(mat) > 0) {
        const auto t = smooth.flow.target_volumes.find(mat);
        target[mat] = t != smooth.flow.target_volumes.end() ? t->second : voxels.volume(mat);
      }
    const HexAdjacency a = hex_adjacency(m);
    const std::vector<double> floor0(m.hexes.size(), 0.0);
    r.volume_restored = restore_hex_volumes(m, a, extract_hex_interfaces(m), target, floor0, smooth.restore_min_quality);
    mr.quality = core::measure_hex_quality(m);
  }
  r.surface = fr.surface;
  r.volume_after = core::hex_material_volume_map(m);
  if (r.volume_before.empty()) r.volume_before = r.volume_after;
  r.quality_before_optimize = mr.optimization.scaled_jacobian_min_before;
  r.quality_after_optimize = mr.optimization.scaled_jacobian_min_after;
  r.optimize_moves = mr.optimization.moves;
  r.targets = mr.move.targets;
  r.targets_reached = mr.move.reached;
  r.targets_partly = mr.move.partly;
  r.moved_rms = mr.displacement_rms, r.moved_max = mr.displacement_max;
  r.target_gap_rms = mr.target_gap_rms, r.target_gap_max = mr.target_gap_max;
  r.interface_angle_before = fr.angle_before;
  r.interface_angle_flow = fr.angle_after;
  r.interface_angle_after = surface_mean_angle(extract_hex_interfaces(m).surface);
  r.inverted = static_cast<std::size_t>(mr.quality.inverted);
  r.extract_seconds = 0;
  r.interior_seconds = mr.move.seconds + mr.optimization.seconds;
  r.seconds = t0.seconds();
  meter.report(1, "done");
  if (mesh_report) *mesh_report = std::move(mr);
  if (smooth_report) *smooth_report = std::move(r);
  return m;
}

SmoothHexInterfacesReport smooth_hex_interfaces(HexMesh& m, const SmoothHexInterfacesParams& p, const Progress& progress) {
  return smooth_hex_interfaces_with(
      m, p, [](SurfaceMesh& s, const GhoFlowParams& fp, const Progress& pr) { return smooth_surface(s, fp, pr); }, progress);
}

namespace {

// The gated move (SmoothHexInterfacesParams::gated_move): the interface vertices sit at their flow
// positions on entry. Targets: those positions for the interface vertices (put back at their input
// positions for now), the input displacement of its one interface neighbour for an interior vertex next
// to exactly one (a pillow copy follows its boundary vertex); then the quality-gated move in rounds.
void gated_move(HexMesh& m, const InterfaceSurface& s, const std::vector<Vector3d>& input, const std::vector<uint8_t>& on_surface,
                const SmoothHexInterfacesParams& p, SmoothHexInterfacesReport& r, const Progress& progress) {
  std::vector<Vector3d> targets = input;
  for (std::size_t i = 0; i < s.tet_vertex.size(); ++i) {
    const auto v = static_cast<std::size_t>(s.tet_vertex[i]);
    targets[v] = m.vertices[v];
    m.vertices[v] = input[v];
  }
  const HexAdjacency a = hex_adjacency(m);
  for (std::size_t v = 0; v < m.vertices.size(); ++v) {
    if (on_surface[v]) continue;
    int32_t only = -1;
    int count = 0;
    for (int32_t n : a.neighbours[v])
      if (on_surface[static_cast<std::size_t>(n)]) only = n, ++count;
    if (count == 1) targets[v] = input[v] + (targets[static_cast<std::size_t>(only)] - input[static_cast<std::size_t>(only)]);
  }
  // The volume guard for the volume-preserving flows only (laplace is the shrinking baseline).
  quality::MoveTowardsParams mp = p.move;
  if (!((p.flow.flow == FlowKind::Gho || p.flow.flow == FlowKind::GhoIso) && p.flow.preserve_volume)) mp.max_volume_change = 0;
  quality::MoveTowardsReport mr;
  quality::move_towards_in_rounds(m, targets, p.move_rounds, mp, &mr, progress);
  r.targets = mr.targets, r.targets_reached = mr.reached, r.targets_partly = mr.partly;
  r.interior_moves = static_cast<std::size_t>(mr.reached + mr.partly);
  r.pulled_back = static_cast<std::size_t>(mr.returned);
  double d2 = 0, g2 = 0;
  for (std::size_t i = 0; i < s.tet_vertex.size(); ++i) {
    const auto v = static_cast<std::size_t>(s.tet_vertex[i]);
    const double d = (m.vertices[v] - input[v]).norm(), g = (m.vertices[v] - targets[v]).norm();
    d2 += d * d, g2 += g * g;
    r.moved_max = std::max(r.moved_max, d), r.target_gap_max = std::max(r.target_gap_max, g);
  }
  if (!s.tet_vertex.empty()) {
    r.moved_rms = std::sqrt(d2 / double(s.tet_vertex.size()));
    r.target_gap_rms = std::sqrt(g2 / double(s.tet_vertex.size()));
  }
}

// gated_move = false: interior vertices relax towards their edge neighbours' centroid (each move the
// largest of 5 halvings that keeps every incident hex above its floor).
void relax_hex_interior(HexMesh& m, const HexAdjacency& a, const std::vector<uint8_t>& on_surface, const std::vector<double>& floor0,
                        const SmoothHexInterfacesParams& p, SmoothHexInterfacesReport& r, core::ProgressMeter& meter) {
  std::vector<double> floor(m.hexes.size());
  for (int sweep = 0; sweep < p.relax_sweeps; ++sweep) {
    meter.check_cancelled();
    for (std::size_t i = 0; i < m.vertices.size(); ++i) {
      if (on_surface[i] || a.neighbours[i].empty()) continue;
      Vector3d c = Vector3d::Zero();
      for (int32_t v : a.neighbours[i]) c += m.vertices[static_cast<std::size_t>(v)];
      c /= double(a.neighbours[i].size());
      for (int32_t h : a.hexes[i])
        floor[static_cast<std::size_t>(h)] = std::min(min_jacobian(m, static_cast<std::size_t>(h)), floor0[static_cast<std::size_t>(h)]);
      Vector3d d = c - m.vertices[i];
      bool moved = false;
      for (int k = 0; k < 5 && !moved; ++k, d *= 0.5)
        if (acceptable(m, a, i, m.vertices[i] + d, floor)) m.vertices[i] += d, moved = true;
      ++(moved ? r.interior_moves : r.interior_rejected);
    }
  }
}

// Vertices of hexes still inverted go back towards their input positions: the largest halving of the
// displacement that leaves their hexes positive, else all the way (the input is valid), until none is.
// Surface vertices go first; interior vertices of a hex whose surface vertices are all back (their
// relaxation was accepted against an already inverted neighbour) follow.
void pull_back_inverted(HexMesh& m, const HexAdjacency& a, const std::vector<Vector3d>& input,
                        const std::vector<uint8_t>& on_surface, SmoothHexInterfacesReport& r, core::ProgressMeter& meter) {
  const std::vector<double> zero(m.hexes.size(), 0.0);
  for (int pass = 0; pass < 60; ++pass) {
    meter.check_cancelled();
    bool any = false;
    for (std::size_t h = 0; h < m.hexes.size(); ++h) {
      if (min_jacobian(m, h) > 0) continue;
      any = true;
      bool surface_back = true;
      for (int32_t v : m.hexes[h])
        if (on_surface[static_cast<std::size_t>(v)] && m.vertices[static_cast<std::size_t>(v)] != input[static_cast<std::size_t>(v)])
          surface_back = false;
      for (int32_t v : m.hexes[h]) {
        const auto i = static_cast<std::size_t>(v);
        if ((!on_surface[i] && !surface_back) || m.vertices[i] == input[i]) continue;
        Vector3d d = m.vertices[i] - input[i];
        bool done = false;
        for (int k = 0; k < 8 && !done; ++k) {
          d *= 0.5;
          if (acceptable(m, a, i, input[i] + d, zero)) m.vertices[i] = input[i] + d, done = true;
        }
        if (!done) m.vertices[i] = input[i];
        ++r.pulled_back;
      }
    }
    if (!any) break;
  }
}

}  // namespace

SmoothHexInterfacesReport smooth_hex_interfaces_with(HexMesh& m, const SmoothHexInterfacesParams& p, const SurfaceFlowFn& flow,
                                                     const Progress& progress) {
  const core::Stopwatch t0;
  core::ProgressMeter meter(progress);
  SmoothHexInterfacesReport r;
  r.volume_before = core::hex_material_volume_map(m);
  const std::vector<Vector3d> input = m.vertices;
  std::vector<double> floor0(m.hexes.size());
  for (std::size_t h = 0; h < m.hexes.size(); ++h) floor0[h] = p.min_volume_fraction * std::max(min_jacobian(m, h), 0.0);
  InterfaceSurface s = extract_hex_interfaces(m);
  r.extract_seconds = t0.seconds();
  r.interface_angle_before = surface_mean_angle(s.surface);
  r.surface = flow(s.surface, p.flow, meter.part(0, 0.6));
  r.interface_angle_flow = surface_mean_angle(s.surface);
  meter.check_cancelled();
  const core::Stopwatch t1;
  std::vector<uint8_t> on_surface(m.vertices.size(), 0);
  for (std::size_t i = 0; i < s.tet_vertex.size(); ++i) {
    m.vertices[static_cast<std::size_t>(s.tet_vertex[i])] = s.surface.vertices[i];
    on_surface[static_cast<std::size_t>(s.tet_vertex[i])] = 1;
  }
  if (p.gated_move) {
    gated_move(m, s, input, on_surface, p, r, meter.part(0.6, 0.85));
  } else {
    const HexAdjacency a = hex_adjacency(m);
    relax_hex_interior(m, a, on_surface, floor0, p, r, meter);
    pull_back_inverted(m, a, input, on_surface, r, meter);
    // The volume-preserving flows only (laplace is the shrinking baseline; none moves no surface vertex).
    const bool keeps_volume = p.flow.flow == FlowKind::Gho || p.flow.flow == FlowKind::GhoIso;
    if (keeps_volume && p.flow.preserve_volume) r.volume_restored = restore_hex_volumes(m, a, s, flow_final_volumes(p.flow, r.volume_before), floor0);
  }
  if (p.optimize && p.flow.flow != FlowKind::None) {
    quality::OptimizeHexReport o;
    quality::optimize_hex(m, p.optimize_params, &o, meter.part(0.85, 0.97));
    r.quality_before_optimize = o.scaled_jacobian_min_before;
    r.quality_after_optimize = o.scaled_jacobian_min_after;
    r.optimize_moves = o.moves;
  }
  r.inverted = 0;
  for (std::size_t h = 0; h < m.hexes.size(); ++h) r.inverted += min_jacobian(m, h) <= 0;
  r.volume_after = core::hex_material_volume_map(m);
  r.interface_angle_after = surface_mean_angle(extract_hex_interfaces(m).surface);
  r.interior_seconds = t1.seconds();
  r.seconds = t0.seconds();
  meter.report(1, "done");
  return r;
}

}  // namespace hewmesh::flow
