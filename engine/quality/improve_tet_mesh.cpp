#include <hewmesh/error.h>
#include <hewmesh/mesh/check_tet_mesh.h>
#include <hewmesh/quality/improve_tet_mesh.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <chrono>
#include <ctime>
#include <cmath>
#include <limits>
#include <queue>

namespace hewmesh::quality {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double mean_edge_length(const TetMesh& m) {
  double sum = 0;
  for (const auto& t : m.tets)
    for (const auto& e : kTetEdges)
      sum += (m.vertices[static_cast<std::size_t>(t[static_cast<std::size_t>(e[0])])] -
              m.vertices[static_cast<std::size_t>(t[static_cast<std::size_t>(e[1])])])
                 .norm();
  return m.tets.empty() ? 0 : sum / (6.0 * static_cast<double>(m.tets.size()));
}

OpCounts& ring_counts(ImprovePassReport& r, int ring) {
  return ring == 3 ? r.flip_32 : ring == 4 ? r.flip_44 : r.edge_removal_5plus;
}

// One topological pass: the bad tets, worst first; for each the best improving 2-3 swap or edge removal.
// Split the longest edge of tet t that split_edge accepts (edges interior to one material), if any, trying
// at most split_edges_per_tet of them, longest first.
bool split_an_edge(TetConnectivity& mesh, VertexRoles& roles, int32_t t, const ImproveTetMeshParams& params,
                   const SmoothVerticesParams& smooth, ImprovePassReport& r, std::vector<int32_t>& added) {
  const auto tet = mesh.tets[static_cast<std::size_t>(t)];
  std::array<std::pair<double, int>, 6> order;
  for (int e = 0; e < 6; ++e) {
    const int32_t a = tet[static_cast<std::size_t>(kTetEdges[static_cast<std::size_t>(e)][0])];
    const int32_t b = tet[static_cast<std::size_t>(kTetEdges[static_cast<std::size_t>(e)][1])];
    order[static_cast<std::size_t>(e)] = {-(mesh.vertices[static_cast<std::size_t>(a)] - mesh.vertices[static_cast<std::size_t>(b)]).squaredNorm(), e};
  }
  std::sort(order.begin(), order.end());
  int tried = 0;
  for (const auto& [len, e] : order) {
    if (tried >= params.split_edges_per_tet) break;
    const int32_t a = tet[static_cast<std::size_t>(kTetEdges[static_cast<std::size_t>(e)][0])];
    const int32_t b = tet[static_cast<std::size_t>(kTetEdges[static_cast<std::size_t>(e)][1])];
    const OpOutcome o = split_edge(mesh, roles, a, b, params.split, smooth, &added);
    if (o == OpOutcome::NotApplicable) {
      ++r.not_applicable;
      continue;
    }
    r.edge_split.attempts++;
    ++tried;
    if (o == OpOutcome::Applied) {
      r.edge_split.successes++;
      return true;
    }
  }
  return false;
}

// Per tet slot, the mesh clock when the slot was last examined by a schedule (grown as slots are added): a
// tet is worth examining again only if a stamp of its vertices is newer (something around it changed).
struct Examined {
  std::vector<uint64_t> at;
  bool fresh(const TetConnectivity& mesh, int32_t t) {
    if (at.size() < mesh.tets.size()) at.resize(mesh.tets.size(), 0);
    return mesh.tet_stamp(t) > at[static_cast<std::size_t>(t)];
  }
  void mark(const TetConnectivity& mesh, int32_t t) {
    if (at.size() < mesh.tets.size()) at.resize(mesh.tets.size(), 0);
    at[static_cast<std::size_t>(t)] = mesh.clock();
  }
};

using Item = std::pair<double, int32_t>;
using MinQueue = std::priority_queue<Item, std::vector<Item>, std::greater<Item>>;

// The live tets below `below` that changed since they were last examined, worst first.
MinQueue bad_tets(const TetConnectivity& mesh, double below, Examined& examined) {
  std::vector<Item> items;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const auto ti = static_cast<int32_t>(t);
    if (!mesh.alive(ti) || !examined.fresh(mesh, ti)) continue;
    const double q = mesh.quality(ti);
    if (q < below) items.push_back({q, ti});
  }
  return MinQueue(std::greater<Item>{}, std::move(items));
}

// One topological pass: the bad tets that changed since the last pass, worst first; for each the best
// improving 2-3 swap or edge removal; the new tets that are still bad are queued again.
void topological_pass(TetConnectivity& mesh, const ImproveTetMeshParams& params, Examined& examined,
                      ImprovePassReport& r) {
  MinQueue queue = bad_tets(mesh, params.flip_below, examined);
  EdgeRemovalPlan best_edge, edge_plan;  // reused: their vectors keep their capacity
  Flip23Plan best_flip, flip_plan;
  std::vector<int32_t> added;
  while (!queue.empty()) {
    const auto [q, t] = queue.top();
    queue.pop();
    if (!mesh.alive(t) || mesh.quality(t) != q) continue;  // replaced or changed since it was queued
    examined.mark(mesh, t);
    const auto tet = mesh.tets[static_cast<std::size_t>(t)];
    double best = -std::numeric_limits<double>::infinity();
    int kind = 0;  // 1: edge removal, 2: 2-3 swap
    if (params.edge_removal)
      for (const auto& e : kTetEdges) {
        const OpOutcome o = plan_edge_removal(mesh, tet[static_cast<std::size_t>(e[0])],
                                              tet[static_cast<std::size_t>(e[1])], params.edge, edge_plan);
        if (o == OpOutcome::NotApplicable) {
          ++r.not_applicable;
          continue;
        }
        ring_counts(r, edge_plan.ring).attempts++;
        if (o == OpOutcome::Applied && edge_plan.new_min > best) {
          best = edge_plan.new_min;
          std::swap(best_edge, edge_plan);
          kind = 1;
        }
      }
    if (params.face_swaps)
      for (int f = 0; f < 4; ++f) {
        const OpOutcome o = plan_flip_23(mesh, t, f, params.flip, flip_plan);
        if (o == OpOutcome::NotApplicable) {
          ++r.not_applicable;
          continue;
        }
        r.flip_23.attempts++;
        if (o == OpOutcome::Applied && flip_plan.new_min > best) {
          best = flip_plan.new_min;
          best_flip = flip_plan;
          kind = 2;
        }
      }
    added.clear();
    if (kind == 1) {
      added = mesh.replace(best_edge.removed, best_edge.added, best_edge.material);
      ring_counts(r, best_edge.ring).successes++;
    } else if (kind == 2) {
      added = mesh.replace({best_flip.removed[0], best_flip.removed[1]},
                           {best_flip.added.begin(), best_flip.added.end()}, best_flip.material);
      r.flip_23.successes++;
    }
    for (int32_t n : added) {
      const double qn = mesh.quality(n);
      if (qn < params.flip_below) queue.push({qn, n});
    }
  }
}

// The edge splits: after swaps and smoothing, the tets still below split_below that changed since they
// were last tried, worst first (only where nothing else worked, so the mesh grows little).
void split_pass(TetConnectivity& mesh, VertexRoles& roles, const ImproveTetMeshParams& params,
                const SmoothVerticesParams& smooth, Examined& examined, ImprovePassReport& r) {
  MinQueue queue = bad_tets(mesh, params.split_below, examined);
  while (!queue.empty()) {
    const auto [q, t] = queue.top();
    queue.pop();
    if (!mesh.alive(t) || mesh.quality(t) != q) continue;
    examined.mark(mesh, t);
    std::vector<int32_t> added;
    if (!split_an_edge(mesh, roles, t, params, smooth, r, added)) continue;
    for (int32_t n : added) {  // halves still bad are split again
      const double qn = mesh.quality(n);
      if (qn < params.split_below) queue.push({qn, n});
    }
  }
}

// The bad boundary and interface caps among the tets below flip_below that changed since they were last looked at,
// worst first (remove_cap.h decides which are caps and bad enough).
void cap_pass(TetConnectivity& mesh, VertexRoles& roles, const ImproveTetMeshParams& params, double deviation,
              VolumeBudget& budget, Examined& examined, ImprovePassReport& r) {
  MinQueue queue = bad_tets(mesh, params.flip_below, examined);
  while (!queue.empty()) {
    const auto [q, t] = queue.top();
    queue.pop();
    if (!mesh.alive(t) || mesh.quality(t) != q) continue;
    examined.mark(mesh, t);
    CapKind kind = CapKind::Boundary;
    const OpOutcome o = remove_cap(mesh, roles, t, params.cap, deviation, &budget, &kind);
    if (o == OpOutcome::NotApplicable) continue;  // not counted: most bad tets are no caps
    OpCounts& c = kind == CapKind::Boundary ? r.cap_removal : r.cap_relabel;
    c.attempts++;
    if (o == OpOutcome::Applied) c.successes++;
  }
}

// The interface edge flips: the tets below flip_below that changed since they were last looked at, worst
// first; for each the best flip among its edges that passes every gate.
void interface_flip_pass(TetConnectivity& mesh, VertexRoles& roles, const ImproveTetMeshParams& params, double deviation,
                         VolumeBudget& budget, Examined& examined, ImprovePassReport& r) {
  MinQueue queue = bad_tets(mesh, params.flip_below, examined);
  InterfaceFlipPlan plan, best;
  while (!queue.empty()) {
    const auto [q, t] = queue.top();
    queue.pop();
    if (!mesh.alive(t) || mesh.quality(t) != q) continue;
    examined.mark(mesh, t);
    const auto tet = mesh.tets[static_cast<std::size_t>(t)];
    bool found = false;
    for (const auto& e : kTetEdges) {
      const OpOutcome o = plan_interface_flip(mesh, roles, tet[static_cast<std::size_t>(e[0])],
                                              tet[static_cast<std::size_t>(e[1])], params.interface_flip, plan);
      if (o == OpOutcome::NotApplicable) continue;  // not counted: most edges are inside one material
      r.interface_flip.attempts++;
      if (o == OpOutcome::Applied && (!found || plan.new_min > best.new_min)) {
        std::swap(best, plan);
        found = true;
      }
    }
    std::vector<int32_t> added;
    if (!found || apply_interface_flip(mesh, roles, best, deviation, &budget, &added) != OpOutcome::Applied) continue;
    r.interface_flip.successes++;
    for (int32_t n : added) {
      const double qn = mesh.quality(n);
      if (qn < params.flip_below) queue.push({qn, n});
    }
  }
}

// The pass's quality summary. The dihedral extremes are tracked as the extreme cosines of the face normals
// (the angle is monotone in them), so only two arccosines are taken instead of six per tet.
void measure_pass(const TetConnectivity& mesh, const ImproveTetMeshParams& params, ImprovePassReport& r) {
  static constexpr std::array<std::array<int, 2>, 6> kFacesAtEdge{{{2, 3}, {1, 3}, {1, 2}, {0, 3}, {0, 2}, {0, 1}}};
  r.joe_liu_min = std::numeric_limits<double>::infinity();
  double cmin = 3, cmax = -3;  // cosines of the normals, clamped to [−1, 1]
  bool flat = false;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    if (!mesh.alive(static_cast<int32_t>(t))) continue;
    const auto& k = mesh.tets[t];
    const std::array<const Eigen::Vector3d*, 4> p{&mesh.vertices[static_cast<std::size_t>(k[0])],
                                                  &mesh.vertices[static_cast<std::size_t>(k[1])],
                                                  &mesh.vertices[static_cast<std::size_t>(k[2])],
                                                  &mesh.vertices[static_cast<std::size_t>(k[3])]};
    const double q = joe_liu_fast(*p[0], *p[1], *p[2], *p[3]);
    r.joe_liu_min = std::min(r.joe_liu_min, q);
    if (q < params.flip_below) ++r.bad_tets;
    ++r.tets;
    std::array<Eigen::Vector3d, 4> n;
    std::array<double, 4> n2;
    for (std::size_t i = 0; i < 4; ++i) {
      const auto& f = kTetFaces[i];
      const Eigen::Vector3d& p0 = *p[static_cast<std::size_t>(f[0])];
      n[i] = (*p[static_cast<std::size_t>(f[1])] - p0).cross(*p[static_cast<std::size_t>(f[2])] - p0);
      n2[i] = n[i].squaredNorm();
    }
    for (const auto& e : kFacesAtEdge) {
      const auto i = static_cast<std::size_t>(e[0]), j = static_cast<std::size_t>(e[1]);
      const double len2 = n2[i] * n2[j];
      if (!(len2 > 0)) {
        flat = true;
        continue;
      }
      const double c = std::clamp(n[i].dot(n[j]) / std::sqrt(len2), -1.0, 1.0);
      cmin = std::min(cmin, c);
      cmax = std::max(cmax, c);
    }
  }
  // As tet_quality.cpp: the dihedral angle is 180° − the angle between the two faces' normals.
  const auto angle_of = [](double c) { return 180.0 - std::acos(c) * 180.0 / 3.14159265358979323846; };
  r.dihedral_min = flat ? 0.0 : cmin > 2 ? 180 : angle_of(cmin);
  r.dihedral_max = cmax < -2 ? 0.0 : angle_of(cmax);
}

// --- surface offset hook (offset_surface_vertex.h) ---
// The tets below offset_below (the mesh's current quality) that changed since they were last looked at,
// worst first; each of their surface vertices tries an offset along the interface normal while the tet
// is still bad.
void offset_pass(TetConnectivity& mesh, VertexRoles& roles, const ImproveTetMeshParams& params,
                 const SmoothVerticesParams& smooth, VolumeBudget& budget, Examined& examined, ImprovePassReport& r) {
  OffsetSurfaceVertexParams op = params.offset;
  op.max_surface_deviation = smooth.max_surface_deviation;
  op.quality = smooth;
  MinQueue queue = bad_tets(mesh, params.offset_below, examined);
  while (!queue.empty()) {
    const auto [q, t] = queue.top();
    queue.pop();
    if (!mesh.alive(t) || mesh.quality(t) != q) continue;
    examined.mark(mesh, t);
    for (int32_t v : mesh.tets[static_cast<std::size_t>(t)]) {
      if (mesh.quality(t) >= params.offset_below) break;
      const OpOutcome o = offset_surface_vertex(mesh, roles, v, op, &budget);
      if (o == OpOutcome::NotApplicable) continue;
      r.surface_offset.attempts++;
      if (o == OpOutcome::Applied) r.surface_offset.successes++;
    }
  }
}
// --- end of the surface offset hook ---

// --- volume restoration hook (restore_volumes.h) ---
// Restore the materials' volumes, reset the budget's drift to what is left, and (if the budget had been
// binding: some drift past half of it) re-stamp the bad tets with a surface vertex so that the smoothing
// retries the moves it refused for want of budget.
void restore_pass(TetConnectivity& mesh, VertexRoles& roles, const ImproveTetMeshParams& params, double deviation,
                  VolumeBudget& budget, ImprovePassReport& r) {
  bool due = false;
  for (std::size_t m = 0; m < budget.reference.size(); ++m)
    due |= budget.reference[m] > 0 &&
           std::abs(budget.change[m]) > params.restore_above * budget.fraction * budget.reference[m];
  if (!due) return;
  RestoreVolumesParams rp = params.restore;
  rp.max_surface_deviation = deviation;
  r.restore = restore_volumes(mesh, roles, budget.reference, rp);
  const std::vector<double> now = live_material_volumes(mesh);
  bool binding = false;
  for (std::size_t m = 0; m < budget.reference.size(); ++m) {
    if (!(budget.reference[m] > 0)) continue;
    binding |= std::abs(budget.change[m]) > 0.5 * budget.fraction * budget.reference[m];
    budget.change[m] = now[m] - budget.reference[m];
  }
  if (!binding) return;
  std::vector<int32_t> bad;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const auto ti = static_cast<int32_t>(t);
    if (!mesh.alive(ti) || mesh.quality(ti) >= params.smooth.smooth_below) continue;
    for (int32_t v : mesh.tets[t])
      if (roles.role[static_cast<std::size_t>(v)] != VertexRole::Interior) {
        bad.push_back(ti);
        break;
      }
  }
  mesh.stamp_tets(bad);
  r.restamped_tets = static_cast<int64_t>(bad.size());
}
// --- end of the volume restoration hook ---

void add(OpCounts& total, const OpCounts& c) {
  total.attempts += c.attempts;
  total.successes += c.successes;
}

}  // namespace

TetMesh improve_tet_mesh(const TetMesh& input, const ImproveTetMeshParams& params, ImproveTetMeshReport* report) {
  const auto t0 = Clock::now();
  ImproveTetMeshReport local;
  ImproveTetMeshReport& rep = report ? *report : local;
  rep = {};
  rep.before = measure_tet_quality(input, params.histograms);
  if (rep.before.inverted > 0)
    fail(ErrorKind::InvalidInput, "improve_tet_mesh: the input has " + std::to_string(rep.before.inverted) +
                                      " inverted or flat tets; quality improvement needs a positively oriented mesh");
  TetConnectivity mesh(input);
  // The combined quality (dihedral_schedule 2: for every operation; 1: for choosing the vertices to smooth).
  const auto use_combined = [&](bool on) {
    mesh.dihedral_weight = !on ? 0
                           : params.dihedral_schedule_angle > 0
                               ? params.smooth.smooth_below / std::sin(params.dihedral_schedule_angle * M_PI / 180)
                               : params.smooth.dihedral_weight;
    mesh.obtuse_bias = on ? params.smooth.obtuse_bias : 1;
  };
  use_combined(params.dihedral_schedule >= 2);
  VertexRoles roles = classify_vertices(mesh);
  rep.interior_vertices = roles.counts[0];
  rep.surface_vertices = roles.counts[1];
  rep.curve_vertices = roles.counts[2];
  rep.corner_vertices = roles.counts[3];
  SmoothVerticesParams smooth = params.smooth;
  smooth.max_surface_deviation = params.max_surface_deviation >= 0
                                     ? params.max_surface_deviation
                                     : params.surface_deviation_fraction * mean_edge_length(input);
  rep.max_surface_deviation = smooth.max_surface_deviation;
  VolumeBudget budget = make_volume_budget(mesh, params.max_volume_change);

  double last_min = rep.before.joe_liu_min;
  double last_dmin = rep.before.dihedral_min, last_dmax = rep.before.dihedral_max;
  rep.stop_reason = "max_passes";
  // What each schedule last looked at (mesh clock per tet slot / vertex): later passes revisit only what
  // changed since.
  Examined topo_examined, split_examined, cap_examined, iflip_examined, offset_examined;
  std::vector<uint64_t> smooth_tried;
  for (int pass = 1; pass <= params.max_passes; ++pass) {
    const auto tp = Clock::now();
    const std::clock_t cp = std::clock();
    ImprovePassReport pr;
    pr.pass = pass;
    auto ts = Clock::now();
    const auto stage = [&ts](double& seconds) {
      const auto now = Clock::now();
      seconds = std::chrono::duration<double>(now - ts).count();
      ts = now;
    };
    if (params.volume_ramp_passes > 0)
      budget.fraction = params.max_volume_change * std::min(1.0, pass / params.volume_ramp_passes);
    if (params.face_swaps || params.edge_removal) topological_pass(mesh, params, topo_examined, pr);
    stage(pr.topological_seconds);
    if (params.smoothing) {
      use_combined(params.dihedral_schedule >= 1);
      const SmoothPassCounts c = smooth_vertices(mesh, roles, smooth, &budget, &smooth_tried);
      use_combined(params.dihedral_schedule >= 2);
      pr.smoothing = {c.attempts, c.successes};
    }
    stage(pr.smoothing_seconds);
    if (params.edge_split) split_pass(mesh, roles, params, smooth, split_examined, pr);
    stage(pr.split_seconds);
    if (params.cap_removal)
      cap_pass(mesh, roles, params, smooth.max_surface_deviation, budget, cap_examined, pr);
    if (params.interface_flips)
      interface_flip_pass(mesh, roles, params, smooth.max_surface_deviation, budget, iflip_examined, pr);
    stage(pr.cap_seconds);
    if (params.surface_offsets) {
      use_combined(true);
      offset_pass(mesh, roles, params, smooth, budget, offset_examined, pr);  // offset_surface_vertex.h
      use_combined(params.dihedral_schedule >= 2);
    }
    if (params.restore_volumes) restore_pass(mesh, roles, params, smooth.max_surface_deviation, budget, pr);  // restore_volumes.h
    measure_pass(mesh, params, pr);
    stage(pr.measure_seconds);
    pr.seconds = since(tp);
    pr.cpu_seconds = static_cast<double>(std::clock() - cp) / CLOCKS_PER_SEC;
    if (params.check_each_pass) {
      const auto check = mesh::check_tet_mesh(mesh.to_mesh());
      if (!check.ok())
        fail(ErrorKind::Internal, "improve_tet_mesh pass " + std::to_string(pass) + " broke the mesh: " + check.summary());
    }
    for (auto [total, c] : {std::pair{&rep.flip_23, pr.flip_23}, {&rep.flip_32, pr.flip_32}, {&rep.flip_44, pr.flip_44},
                            {&rep.edge_removal_5plus, pr.edge_removal_5plus}, {&rep.edge_split, pr.edge_split},
                            {&rep.smoothing, pr.smoothing}, {&rep.cap_removal, pr.cap_removal},
                            {&rep.cap_relabel, pr.cap_relabel}, {&rep.interface_flip, pr.interface_flip},
                            {&rep.surface_offset, pr.surface_offset}})
      add(*total, c);
    rep.passes.push_back(pr);
    if (params.target_min_dihedral > 0 && pr.dihedral_min >= params.target_min_dihedral) {
      rep.stop_reason = "target_min_dihedral";
      break;
    }
    if (pr.flip_23.successes + pr.flip_32.successes + pr.flip_44.successes + pr.edge_removal_5plus.successes +
            pr.edge_split.successes + pr.smoothing.successes + pr.cap_removal.successes +
            pr.cap_relabel.successes + pr.interface_flip.successes + pr.surface_offset.successes == 0) {
      rep.stop_reason = "converged";  // nothing changed, so a further pass would look at nothing
      break;
    }
    // Progress: the worst Joe–Liu or one of the dihedral extremes moved by a useful amount.
    if (pr.joe_liu_min < last_min + params.min_pass_gain && pr.dihedral_min < last_dmin + params.min_pass_angle &&
        pr.dihedral_max > last_dmax - params.min_pass_angle) {
      rep.stop_reason = "no_improvement";
      break;
    }
    last_min = std::max(last_min, pr.joe_liu_min);
    last_dmin = std::max(last_dmin, pr.dihedral_min);
    last_dmax = std::min(last_dmax, pr.dihedral_max);
  }
  if (params.restore_volumes) {  // restore_volumes.h: the output's volumes within restore.tolerance
    RestoreVolumesParams rp = params.restore;
    rp.max_surface_deviation = smooth.max_surface_deviation;
    rep.final_restore = restore_volumes(mesh, roles, budget.reference, rp);
  }
  TetMesh out = mesh.to_mesh();
  rep.after = measure_tet_quality(out, params.histograms);
  rep.interface_after = measure_surface_deviation(roles, out.vertices);
  for (const auto& mb : rep.before.materials)
    for (const auto& ma : rep.after.materials)
      if (ma.material == mb.material && mb.volume > 0)
        rep.max_relative_volume_change =
            std::max(rep.max_relative_volume_change, std::abs(ma.volume - mb.volume) / mb.volume);
  rep.seconds = since(t0);
  return out;
}

}  // namespace hewmesh::quality
