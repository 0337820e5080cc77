#include "improve_schedule.h"

#include <hewmesh/core/material_volumes.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>

namespace hewmesh::quality::detail {

bool Examined::fresh(const core::TetConnectivity& mesh, int32_t t) {
  if (at.size() < mesh.tets.size()) at.resize(mesh.tets.size(), 0);
  return mesh.tet_stamp(t) > at[static_cast<std::size_t>(t)];
}

void Examined::mark(const core::TetConnectivity& mesh, int32_t t) {
  if (at.size() < mesh.tets.size()) at.resize(mesh.tets.size(), 0);
  at[static_cast<std::size_t>(t)] = mesh.clock();
}

namespace {

using Item = std::pair<double, int32_t>;
using MinQueue = std::priority_queue<Item, std::vector<Item>, std::greater<Item>>;

// The live tets below `below` that changed since they were last examined, worst first.
MinQueue bad_tets(const core::TetConnectivity& mesh, double below, Examined& examined) {
  std::vector<Item> items;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const auto ti = static_cast<int32_t>(t);
    if (!mesh.alive(ti) || !examined.fresh(mesh, ti)) continue;
    const double q = mesh.quality(ti);
    if (q < below) items.push_back({q, ti});
  }
  return MinQueue(std::greater<Item>{}, std::move(items));
}

// The next queued tet that is still what it was when queued (not replaced, quality unchanged), marked as
// examined; -1 when the queue is empty. Checks for cancellation every kCancelStride tets.
int32_t next_tet(MinQueue& queue, core::TetConnectivity& mesh, Examined& examined, core::ProgressMeter& meter, int& count) {
  while (!queue.empty()) {
    if (++count % kCancelStride == 0) meter.check_cancelled();
    const auto [q, t] = queue.top();
    queue.pop();
    if (!mesh.alive(t) || mesh.quality(t) != q) continue;
    examined.mark(mesh, t);
    return t;
  }
  return -1;
}

void push_bad(MinQueue& queue, const core::TetConnectivity& mesh, const std::vector<int32_t>& added, double below) {
  for (int32_t n : added) {
    const double qn = mesh.quality(n);
    if (qn < below) queue.push({qn, n});
  }
}

OpCounts& ring_counts(ImprovePassReport& r, int ring) {
  return ring == 3 ? r.flip_32 : ring == 4 ? r.flip_44 : r.edge_removal_5plus;
}

// The best improving topological operation on tet t: 1 an edge removal (in best_edge), 2 a 2-3 swap (in
// best_flip), 0 none.
struct TopologicalPlans {
  EdgeRemovalPlan best_edge, edge_plan;  // reused: their vectors keep their capacity
  Flip23Plan best_flip, flip_plan;
};

int best_topological_operation(const core::TetConnectivity& mesh, int32_t t, const ImproveTetMeshParams& params,
                               TopologicalPlans& p, ImprovePassReport& r) {
  const auto tet = mesh.tets[static_cast<std::size_t>(t)];
  double best = -std::numeric_limits<double>::infinity();
  int kind = 0;
  if (params.edge_removal)
    for (const auto& e : kTetEdges) {
      const core::OpOutcome o = plan_edge_removal(mesh, tet[static_cast<std::size_t>(e[0])],
                                                  tet[static_cast<std::size_t>(e[1])], params.edge, p.edge_plan);
      if (o == core::OpOutcome::NotApplicable) {
        ++r.not_applicable;
        continue;
      }
      ring_counts(r, p.edge_plan.ring).attempts++;
      if (o == core::OpOutcome::Applied && p.edge_plan.new_min > best) {
        best = p.edge_plan.new_min;
        std::swap(p.best_edge, p.edge_plan);
        kind = 1;
      }
    }
  if (params.face_swaps)
    for (int f = 0; f < 4; ++f) {
      const core::OpOutcome o = plan_flip_23(mesh, t, f, params.flip, p.flip_plan);
      if (o == core::OpOutcome::NotApplicable) {
        ++r.not_applicable;
        continue;
      }
      r.flip_23.attempts++;
      if (o == core::OpOutcome::Applied && p.flip_plan.new_min > best) {
        best = p.flip_plan.new_min;
        p.best_flip = p.flip_plan;
        kind = 2;
      }
    }
  return kind;
}

// Split the longest edge of tet t that split_edge accepts (edges interior to one material), if any, trying
// at most split_edges_per_tet of them, longest first. dropped gets the tets around the edges whose
// smoothed trial was dropped (split_edge.h).
bool split_an_edge(core::TetConnectivity& mesh, VertexRoles& roles, int32_t t, const ImproveTetMeshParams& params,
                   const SmoothVerticesParams& smooth, ImprovePassReport& r, std::vector<int32_t>& added,
                   std::vector<int32_t>& dropped) {
  const auto tet = mesh.tets[static_cast<std::size_t>(t)];
  const auto end = [&](int e, int k) {
    return tet[static_cast<std::size_t>(kTetEdges[static_cast<std::size_t>(e)][static_cast<std::size_t>(k)])];
  };
  std::array<std::pair<double, int>, 6> order;
  for (int e = 0; e < 6; ++e)
    order[static_cast<std::size_t>(e)] = {
        -(mesh.vertices[static_cast<std::size_t>(end(e, 0))] - mesh.vertices[static_cast<std::size_t>(end(e, 1))]).squaredNorm(), e};
  std::sort(order.begin(), order.end());
  int tried = 0;
  for (const auto& [len, e] : order) {
    if (tried >= params.split_edges_per_tet) break;
    const core::OpOutcome o = split_edge(mesh, roles, end(e, 0), end(e, 1), params.split, smooth, &added, &dropped);
    if (o == core::OpOutcome::NotApplicable) {
      ++r.not_applicable;
      continue;
    }
    r.edge_split.attempts++;
    ++tried;
    if (o == core::OpOutcome::Applied) {
      r.edge_split.successes++;
      return true;
    }
  }
  return false;
}

}  // namespace

void topological_pass(core::TetConnectivity& mesh, const ImproveTetMeshParams& params, Examined& examined,
                      ImprovePassReport& r, core::ProgressMeter& meter) {
  MinQueue queue = bad_tets(mesh, params.flip_below, examined);
  TopologicalPlans plans;
  std::vector<int32_t> added;
  int count = 0;
  for (int32_t t; (t = next_tet(queue, mesh, examined, meter, count)) >= 0;) {
    const int kind = best_topological_operation(mesh, t, params, plans, r);
    added.clear();
    if (kind == 1) {
      added = mesh.replace(plans.best_edge.removed, plans.best_edge.added, plans.best_edge.material);
      ring_counts(r, plans.best_edge.ring).successes++;
    } else if (kind == 2) {
      added = mesh.replace({plans.best_flip.removed[0], plans.best_flip.removed[1]},
                           {plans.best_flip.added.begin(), plans.best_flip.added.end()}, plans.best_flip.material);
      r.flip_23.successes++;
    }
    push_bad(queue, mesh, added, params.flip_below);
  }
}

// The splits go only where nothing else worked, so the mesh grows little. Unless params.split.revisit_rings,
// the tets around a dropped trial's edge leave this pass's queue and are tried again in the next
// (split_edge.h).
void split_pass(core::TetConnectivity& mesh, VertexRoles& roles, const ImproveTetMeshParams& params,
                const SmoothVerticesParams& smooth, Examined& examined, ImprovePassReport& r, core::ProgressMeter& meter) {
  MinQueue queue = bad_tets(mesh, params.split_below, examined);
  std::vector<char> later;
  std::vector<int32_t> added, dropped;
  int count = 0;
  while (!queue.empty()) {
    if (++count % kCancelStride == 0) meter.check_cancelled();
    const auto [q, t] = queue.top();
    queue.pop();
    if (!mesh.alive(t) || mesh.quality(t) != q) continue;
    if (static_cast<std::size_t>(t) < later.size() && later[static_cast<std::size_t>(t)]) continue;
    examined.mark(mesh, t);
    added.clear();
    dropped.clear();
    const bool split = split_an_edge(mesh, roles, t, params, smooth, r, added, dropped);
    if (!params.split.revisit_rings && !dropped.empty()) {
      if (later.size() < mesh.tets.size()) later.resize(mesh.tets.size(), 0);
      if (examined.at.size() < mesh.tets.size()) examined.at.resize(mesh.tets.size(), 0);
      for (int32_t d : dropped) {
        later[static_cast<std::size_t>(d)] = 1;
        examined.at[static_cast<std::size_t>(d)] = 0;
      }
    }
    for (int32_t n : added)  // a slot the split reused
      if (static_cast<std::size_t>(n) < later.size()) later[static_cast<std::size_t>(n)] = 0;
    if (split) push_bad(queue, mesh, added, params.split_below);  // halves still bad are split again
  }
}

void cap_pass(core::TetConnectivity& mesh, VertexRoles& roles, const ImproveTetMeshParams& params, double deviation,
              VolumeBudget& budget, Examined& examined, ImprovePassReport& r, core::ProgressMeter& meter) {
  MinQueue queue = bad_tets(mesh, params.flip_below, examined);
  int count = 0;
  for (int32_t t; (t = next_tet(queue, mesh, examined, meter, count)) >= 0;) {
    CapKind kind = CapKind::Boundary;
    const core::OpOutcome o = remove_cap(mesh, roles, t, params.cap, deviation, &budget, &kind);
    if (o == core::OpOutcome::NotApplicable) continue;  // not counted: most bad tets are no caps
    OpCounts& c = kind == CapKind::Boundary ? r.cap_removal : r.cap_relabel;
    c.attempts++;
    if (o == core::OpOutcome::Applied) c.successes++;
  }
}

void interface_flip_pass(core::TetConnectivity& mesh, VertexRoles& roles, const ImproveTetMeshParams& params,
                         double deviation, VolumeBudget& budget, Examined& examined, ImprovePassReport& r,
                         core::ProgressMeter& meter) {
  MinQueue queue = bad_tets(mesh, params.flip_below, examined);
  InterfaceFlipPlan plan, best;
  int count = 0;
  for (int32_t t; (t = next_tet(queue, mesh, examined, meter, count)) >= 0;) {
    const auto tet = mesh.tets[static_cast<std::size_t>(t)];
    bool found = false;
    for (const auto& e : kTetEdges) {
      const core::OpOutcome o = plan_interface_flip(mesh, roles, tet[static_cast<std::size_t>(e[0])],
                                                    tet[static_cast<std::size_t>(e[1])], params.interface_flip, plan);
      if (o == core::OpOutcome::NotApplicable) continue;  // not counted: most edges are inside one material
      r.interface_flip.attempts++;
      if (o == core::OpOutcome::Applied && (!found || plan.new_min > best.new_min)) {
        std::swap(best, plan);
        found = true;
      }
    }
    std::vector<int32_t> added;
    if (!found || apply_interface_flip(mesh, roles, best, deviation, &budget, &added) != core::OpOutcome::Applied) continue;
    r.interface_flip.successes++;
    push_bad(queue, mesh, added, params.flip_below);
  }
}

void offset_pass(core::TetConnectivity& mesh, VertexRoles& roles, const ImproveTetMeshParams& params,
                 const SmoothVerticesParams& smooth, VolumeBudget& budget, Examined& examined, ImprovePassReport& r,
                 core::ProgressMeter& meter) {
  OffsetSurfaceVertexParams op = params.offset;
  op.max_surface_deviation = smooth.max_surface_deviation;
  op.quality = smooth;
  MinQueue queue = bad_tets(mesh, params.offset_below, examined);
  int count = 0;
  for (int32_t t; (t = next_tet(queue, mesh, examined, meter, count)) >= 0;)
    for (int32_t v : mesh.tets[static_cast<std::size_t>(t)]) {
      if (mesh.quality(t) >= params.offset_below) break;
      const core::OpOutcome o = offset_surface_vertex(mesh, roles, v, op, &budget);
      if (o == core::OpOutcome::NotApplicable) continue;
      r.surface_offset.attempts++;
      if (o == core::OpOutcome::Applied) r.surface_offset.successes++;
    }
}

void restore_pass(core::TetConnectivity& mesh, VertexRoles& roles, const ImproveTetMeshParams& params, double deviation,
                  VolumeBudget& budget, ImprovePassReport& r, core::ProgressMeter& meter) {
  bool due = false;
  for (std::size_t m = 0; m < budget.reference.size(); ++m)
    due |= budget.reference[m] > 0 &&
           std::abs(budget.change[m]) > params.restore_above * budget.fraction * budget.reference[m];
  if (!due) return;
  meter.check_cancelled();
  RestoreVolumesParams rp = params.restore;
  rp.max_surface_deviation = deviation;
  r.restore = restore_volumes(mesh, roles, budget.reference, rp, meter.cancellation());
  const std::vector<double> now = core::live_material_volumes(mesh);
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

}  // namespace hewmesh::quality::detail
