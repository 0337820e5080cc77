#include "improve_parts.h"

#include "../core/parallel.h"

#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/core/progress_meter.h>
#include <hewmesh/core/stopwatch.h>
#include <hewmesh/core/tet_connectivity.h>
#include <hewmesh/error.h>
#include <hewmesh/quality/tet_submesh.h>

#include <Eigen/Core>

#include <algorithm>
#include <atomic>
#include <exception>
#include <limits>
#include <mutex>
#include <string>
#include <thread>

#include "improve_passes.h"

namespace hewmesh::quality::detail {
namespace {

// The part of every tet: slabs across the longest axis of the bounding box by tet centroid, cut where the
// running weight (1, or 1 + bad_tet_weight below flip_below) passes k/parts of the total.
std::vector<int> slab_of_tets(const TetMesh& m, const ImproveTetMeshParams& params, int parts) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& x : m.vertices) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  const std::size_t n = m.tets.size();
  std::vector<double> c(n), w(n);
  double total = 0;
  for (std::size_t t = 0; t < n; ++t) {
    const auto& k = m.tets[t];
    const auto& a = m.vertices[static_cast<std::size_t>(k[0])];
    const auto& b = m.vertices[static_cast<std::size_t>(k[1])];
    const auto& d = m.vertices[static_cast<std::size_t>(k[2])];
    const auto& e = m.vertices[static_cast<std::size_t>(k[3])];
    c[t] = a[axis] + b[axis] + d[axis] + e[axis];
    w[t] = 1 + (core::joe_liu_fast(a, b, d, e) < params.flip_below ? params.bad_tet_weight : 0);
    total += w[t];
  }
  std::vector<int32_t> order(n);
  for (std::size_t t = 0; t < n; ++t) order[t] = static_cast<int32_t>(t);
  std::sort(order.begin(), order.end(), [&](int32_t x, int32_t y) {
    const double cx = c[static_cast<std::size_t>(x)], cy = c[static_cast<std::size_t>(y)];
    return cx != cy ? cx < cy : x < y;
  });
  std::vector<int> slab(n);
  double run = 0;
  for (int32_t t : order) {
    slab[static_cast<std::size_t>(t)] = std::min(parts - 1, static_cast<int>(run * parts / total));
    run += w[static_cast<std::size_t>(t)];
  }
  return slab;
}

// The cut vertices of the slabs: a vertex of tets of two slabs, labelled with the lower one; -1 elsewhere.
std::vector<int32_t> cut_vertices(const TetMesh& m, const std::vector<int>& slab) {
  std::vector<int32_t> cut(m.vertices.size(), -1);
  std::vector<int> first(m.vertices.size(), -1);
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (int32_t v : m.tets[t]) {
      int& f = first[static_cast<std::size_t>(v)];
      if (f < 0) {
        f = slab[t];
      } else if (f != slab[t]) {
        const int lo = std::min(f, slab[t]);
        int32_t& c = cut[static_cast<std::size_t>(v)];
        c = c < 0 ? lo : std::min<int32_t>(c, lo);
      }
    }
  return cut;
}

// Each job's tets (job[t] >= 0) cut into `pieces` slabs across the longest axis of their centroids' box,
// by tet count: job j's piece k becomes job j * pieces + k. A band round a cut is one thin slab across
// the whole mesh, so without this the bands phase runs on one thread while the others wait.
std::vector<int> split_jobs(const TetMesh& m, const std::vector<int>& job, int jobs, int pieces) {
  if (pieces <= 1) return job;
  const std::size_t n = m.tets.size();
  std::vector<Eigen::Vector3d> c(n);
  std::vector<Eigen::Vector3d> lo(static_cast<std::size_t>(jobs), Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()));
  std::vector<Eigen::Vector3d> hi(static_cast<std::size_t>(jobs), -lo[0]);
  for (std::size_t t = 0; t < n; ++t) {
    if (job[t] < 0) continue;
    const auto& k = m.tets[t];
    c[t] = m.vertices[static_cast<std::size_t>(k[0])] + m.vertices[static_cast<std::size_t>(k[1])] +
           m.vertices[static_cast<std::size_t>(k[2])] + m.vertices[static_cast<std::size_t>(k[3])];
    auto j = static_cast<std::size_t>(job[t]);
    lo[j] = lo[j].cwiseMin(c[t]);
    hi[j] = hi[j].cwiseMax(c[t]);
  }
  std::vector<std::vector<int32_t>> members = tets_by_job(job, jobs);
  std::vector<int> out(n, -1);
  for (std::size_t j = 0; j < members.size(); ++j) {
    auto& mem = members[j];
    int axis = 0;
    (hi[j] - lo[j]).maxCoeff(&axis);
    std::sort(mem.begin(), mem.end(), [&](int32_t x, int32_t y) {
      const double cx = c[static_cast<std::size_t>(x)][axis], cy = c[static_cast<std::size_t>(y)][axis];
      return cx != cy ? cx < cy : x < y;
    });
    for (std::size_t i = 0; i < mem.size(); ++i)
      out[static_cast<std::size_t>(mem[i])] =
          static_cast<int>(j) * pieces + static_cast<int>(i * static_cast<std::size_t>(pieces) / mem.size());
  }
  return out;
}

// Vertex → tets incidence in compressed rows: the tets of v are incident[offsets[v], offsets[v + 1]).
struct VertexTets {
  std::vector<int32_t> offsets, incident;
};

VertexTets vertex_tets(const TetMesh& m) {
  const std::size_t nv = m.vertices.size();
  VertexTets vt;
  vt.offsets.assign(nv + 1, 0);
  for (const auto& k : m.tets)
    for (int32_t v : k) vt.offsets[static_cast<std::size_t>(v) + 1]++;
  for (std::size_t v = 0; v < nv; ++v) vt.offsets[v + 1] += vt.offsets[v];
  vt.incident.resize(static_cast<std::size_t>(vt.offsets[nv]));
  std::vector<int32_t> fill(vt.offsets.begin(), vt.offsets.end() - 1);
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (int32_t v : m.tets[t]) vt.incident[static_cast<std::size_t>(fill[static_cast<std::size_t>(v)]++)] = static_cast<int32_t>(t);
  return vt;
}

// Union-find over region labels, a merge keeping the lower label as the root.
struct RegionMerge {
  std::vector<int> parent;
  explicit RegionMerge(int n) : parent(static_cast<std::size_t>(n)) {
    for (int i = 0; i < n; ++i) parent[static_cast<std::size_t>(i)] = i;
  }
  int root(int x) {
    while (parent[static_cast<std::size_t>(x)] != x)
      x = parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    return x;
  }
  void unite(int x, int y) {
    x = root(x), y = root(y);
    if (x != y) parent[static_cast<std::size_t>(std::max(x, y))] = std::min(x, y);
  }
};

// Per-run fractions of one phase, passed on as their mean (the runs report from their own threads).
class PhaseProgress {
 public:
  PhaseProgress(const Progress& progress, std::size_t runs) : meter_(progress), done_(runs, 0.0) {}
  Progress run(std::size_t i) {
    Progress p = meter_.cancellation();
    if (meter_.reporting())
      p.on_update = [this, i](double f, const std::string& detail) {
        double mean = 0;
        {
          const std::lock_guard<std::mutex> lock(mutex_);
          done_[i] = f;
          for (double d : done_) mean += d / static_cast<double>(done_.size());
        }
        meter_.report(mean, detail);
      };
    return p;
  }

 private:
  core::ProgressMeter meter_;
  std::mutex mutex_;
  std::vector<double> done_;
};

struct PartRun {
  TetSubmesh sub;
  ImproveTetMeshReport rep;
  std::exception_ptr error;
};

// Improve each part on its own (the serial algorithm on the part, with its locked vertices), `threads` at a
// time; the parts' meshes and roles are replaced by the improved ones. After an error (a cancel) no
// further part starts; the first part's error in part order is rethrown once every thread has stopped.
void improve_parts(std::vector<PartRun>& runs, const ImproveTetMeshParams& params, const SmoothVerticesParams& smooth,
                   int threads, const Progress& progress) {
  PhaseProgress phase(progress, runs.size());
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  const auto worker = [&] {
    for (std::size_t i; !failed.load() && (i = next++) < runs.size();) {
      PartRun& run = runs[i];
      try {
        core::TetConnectivity mesh(run.sub.mesh);
        ImprovePassReport before;
        measure_pass(mesh, run.sub.roles, params, before);
        run_improvement(mesh, run.sub.roles, params, smooth, before, false, run.rep, phase.run(i));
        run.sub.mesh = mesh.to_mesh();
      } catch (...) {
        run.error = std::current_exception();
        failed = true;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int k = 1; k < std::min<int>(threads, static_cast<int>(runs.size())); ++k) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  for (auto& run : runs)
    if (run.error) std::rethrow_exception(run.error);
}

// A restoration report of several parts: counts and seconds summed, extremes over the parts.
void merge_restore(RestoreVolumesReport& into, const RestoreVolumesReport& p) {
  into.rounds = std::max(into.rounds, p.rounds);
  into.moved += p.moved;
  into.rejected += p.rejected;
  into.drift_before = std::max(into.drift_before, p.drift_before);
  into.drift_after = std::max(into.drift_after, p.drift_after);
  into.max_offset = std::max(into.max_offset, p.max_offset);
  into.seconds += p.seconds;
}

// One pass's report of several parts: counts summed, quality extremes over the parts, wall seconds the
// slowest part's, CPU seconds summed.
void merge_pass(ImprovePassReport& into, const ImprovePassReport& p, bool first) {
  add_counts(into, p);
  into.not_applicable += p.not_applicable;
  into.tets += p.tets;
  into.bad_tets += p.bad_tets;
  into.joe_liu_min = first ? p.joe_liu_min : std::min(into.joe_liu_min, p.joe_liu_min);
  into.dihedral_min = first ? p.dihedral_min : std::min(into.dihedral_min, p.dihedral_min);
  into.dihedral_max = first ? p.dihedral_max : std::max(into.dihedral_max, p.dihedral_max);
  for (auto [x, y] : {std::pair{&into.seconds, p.seconds}, {&into.topological_seconds, p.topological_seconds},
                      {&into.smoothing_seconds, p.smoothing_seconds}, {&into.split_seconds, p.split_seconds},
                      {&into.cap_seconds, p.cap_seconds}, {&into.measure_seconds, p.measure_seconds}})
    *x = std::max(*x, y);
  into.cpu_seconds += p.cpu_seconds;
  merge_restore(into.restore, p.restore);
  into.restamped_tets += p.restamped_tets;
}

// The reports of one phase's parts into rep: passes merged by number (marked with the phase), totals,
// final restorations and stop reasons.
void merge_phase(ImproveTetMeshReport& rep, const std::vector<PartRun>& runs, int phase) {
  std::vector<ImprovePassReport> passes;
  std::string reasons;
  for (const auto& run : runs) {
    for (std::size_t i = 0; i < run.rep.passes.size(); ++i) {
      if (passes.size() <= i) passes.emplace_back();
      merge_pass(passes[i], run.rep.passes[i], passes[i].pass == 0);
      passes[i].pass = static_cast<int>(i) + 1;
      passes[i].phase = phase;
    }
    add_counts(rep, run.rep);
    merge_restore(rep.final_restore, run.rep.final_restore);
    if (reasons.find(run.rep.stop_reason) == std::string::npos) reasons += (reasons.empty() ? "" : ",") + run.rep.stop_reason;
  }
  rep.passes.insert(rep.passes.end(), passes.begin(), passes.end());
  rep.stop_reason += (rep.stop_reason.empty() ? "" : "; ") +
                     std::string(phase == 1 ? "parts: " : phase == 2 ? "bands: " : "cleanup: ") + reasons;
}

}  // namespace

int improvement_parts(const TetMesh& input, const ImproveTetMeshParams& params) {
  if (params.parts <= 1) return 1;
  const auto n = static_cast<int64_t>(input.tets.size());
  const int64_t per = std::max<int64_t>(1, params.min_part_tets);
  if (n < 2 * per) return 1;
  return static_cast<int>(std::min<int64_t>(params.parts, n / per));
}

int improvement_threads(const ImproveTetMeshParams& params) {
  return core::detail::resolve_threads(params.threads);  // 0: what TBB may use (hewmesh --threads limits it)
}

std::vector<std::vector<int32_t>> tets_by_job(const std::vector<int>& job, int jobs) {
  std::vector<std::vector<int32_t>> out(static_cast<std::size_t>(jobs));
  for (std::size_t t = 0; t < job.size(); ++t)
    if (job[t] >= 0) out[static_cast<std::size_t>(job[t])].push_back(static_cast<int32_t>(t));
  return out;
}

std::vector<int> grow_regions(const TetMesh& m, const std::vector<int32_t>& seed, int rings, int& regions) {
  const std::size_t nv = m.vertices.size(), nt = m.tets.size();
  const VertexTets vt = vertex_tets(m);
  // The seeds' labels spread ring by ring to the vertices of their tets; labels that meet are merged.
  int labels = 0;
  std::vector<int> label(nv, -1);
  std::vector<int32_t> frontier;
  for (std::size_t v = 0; v < std::min(nv, seed.size()); ++v)
    if (seed[v] >= 0) {
      label[v] = seed[v];
      labels = std::max(labels, seed[v] + 1);
      frontier.push_back(static_cast<int32_t>(v));
    }
  RegionMerge merge(labels);
  for (int ring = 1; ring < rings; ++ring) {
    std::vector<int32_t> next;
    for (int32_t v : frontier)
      for (int32_t i = vt.offsets[static_cast<std::size_t>(v)]; i < vt.offsets[static_cast<std::size_t>(v) + 1]; ++i)
        for (int32_t u : m.tets[static_cast<std::size_t>(vt.incident[static_cast<std::size_t>(i)])]) {
          int& lu = label[static_cast<std::size_t>(u)];
          if (lu < 0) {
            lu = label[static_cast<std::size_t>(v)];
            next.push_back(u);
          } else {
            merge.unite(lu, label[static_cast<std::size_t>(v)]);
          }
        }
    frontier = std::move(next);
  }
  // A tet with a labelled vertex is in that region (merging the labels of its vertices).
  std::vector<int> region(nt, -1);
  for (std::size_t t = 0; t < nt; ++t)
    for (int32_t v : m.tets[t]) {
      const int l = label[static_cast<std::size_t>(v)];
      if (l < 0) continue;
      if (region[t] < 0) region[t] = l;
      else merge.unite(region[t], l);
    }
  // Number the merged regions 0.. in order of their lowest seed label.
  std::vector<int> number(static_cast<std::size_t>(labels), -1);
  regions = 0;
  for (int i = 0; i < labels; ++i)
    if (merge.root(i) == i) number[static_cast<std::size_t>(i)] = regions++;
  for (int& r : region)
    if (r >= 0) r = number[static_cast<std::size_t>(merge.root(r))];
  return region;
}

void run_phase(TetMesh& whole, VertexRoles& roles, const std::vector<std::vector<int32_t>>& jobs,
               const ImproveTetMeshParams& params, const SmoothVerticesParams& smooth, int threads, int phase,
               ImproveTetMeshReport& rep, const Progress& progress) {
  core::ProgressMeter meter(progress);
  const std::vector<int32_t> counts = vertex_tet_counts(whole);
  std::vector<PartRun> runs(jobs.size());
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    meter.check_cancelled();
    runs[i].sub = extract_submesh(whole, roles, counts, jobs[i]);
  }
  if (phase == 1)
    for (const auto& run : runs) rep.locked_vertices += run.sub.locked;
  improve_parts(runs, params, smooth, threads, meter.part(0, 1));
  meter.check_cancelled();
  std::vector<TetSubmesh> subs;
  subs.reserve(runs.size());
  for (auto& run : runs) subs.push_back(std::move(run.sub));
  splice_submeshes(whole, roles, subs);
  for (auto& run : runs) run.sub = {};
  merge_phase(rep, runs, phase);
  if (params.check_each_pass) {
    const auto check = core::check_tet_mesh(whole);
    if (!check.ok())
      fail(ErrorKind::Internal, "improve_tet_mesh phase " + std::to_string(phase) + " broke the mesh: " + check.summary());
  }
}

TetMesh improve_in_parts(const TetMesh& input, const ImproveTetMeshParams& params, const SmoothVerticesParams& smooth,
                         int parts, int threads, VertexRoles& roles, ImproveTetMeshReport& rep, const Progress& progress) {
  core::ProgressMeter meter(progress);
  TetMesh whole = input;
  // Phase 1: the slabs.
  const core::Stopwatch t1;
  const std::vector<int> slab = slab_of_tets(whole, params, parts);
  meter.check_cancelled();
  const std::vector<int32_t> cut = cut_vertices(whole, slab);
  {
    ImproveTetMeshParams p1 = params;
    if (params.part_passes > 0) p1.max_passes = params.part_passes;
    run_phase(whole, roles, tets_by_job(slab, parts), p1, smooth, threads, 1, rep, meter.part(0, 0.7));
  }
  rep.parts_seconds = t1.seconds();
  // Phase 2: the bands round the cuts (vertex indices are kept, so the cut vertices are still those).
  const core::Stopwatch t2;
  int bands = 0;
  const std::vector<int> band = grow_regions(whole, cut, params.band_rings, bands);
  meter.check_cancelled();
  for (int b : band) rep.band_tets += b >= 0;
  if (bands > 0) {
    const int pieces = std::max(1, params.band_pieces);
    run_phase(whole, roles, tets_by_job(split_jobs(whole, band, bands, pieces), bands * pieces), params, smooth,
              threads, 2, rep, meter.part(0.7, 1));
  }
  rep.band_seconds = t2.seconds();
  return whole;
}

}  // namespace hewmesh::quality::detail
