#include <hewmesh/error.h>
#include <hewmesh/core/hex_topology.h>
#include <hewmesh/core/hex_quality.h>
#include <hewmesh/core/material_volumes.h>
#include <hewmesh/quality/optimize_hex.h>
#include <hewmesh/core/progress_meter.h>
#include <hewmesh/core/stopwatch.h>

#include "../core/parallel.h"

#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <unordered_map>

namespace hewmesh::quality {
namespace {

enum class Role : uint8_t { Free, Surface, Fixed, Unknown };

struct Incidence {
  std::vector<int64_t> start;
  std::vector<int32_t> hex;
};

Incidence vertex_hexes(const HexMesh& m) {
  Incidence inc;
  inc.start.assign(m.vertices.size() + 1, 0);
  for (const auto& h : m.hexes)
    for (int32_t v : h) inc.start[static_cast<std::size_t>(v) + 1]++;
  for (std::size_t v = 0; v < m.vertices.size(); ++v) inc.start[v + 1] += inc.start[v];
  inc.hex.resize(static_cast<std::size_t>(inc.start.back()));
  std::vector<int64_t> fill(inc.start.begin(), inc.start.end() - 1);
  for (std::size_t h = 0; h < m.hexes.size(); ++h)
    for (int32_t v : m.hexes[h]) inc.hex[static_cast<std::size_t>(fill[static_cast<std::size_t>(v)]++)] = static_cast<int32_t>(h);
  return inc;
}

// Corner quality min(SJ, 3/κ): the scaled Jacobian unless the corner is stretched so much that its
// condition number exceeds 3/SJ; ≥ 0.3 means SJ ≥ 0.3 and κ ≤ 10; ≤ 0 for an inverted corner. The same
// values as corner_scaled_jacobian and corner_condition (hex_quality.h), computed from one set of
// cross products since this is the optimiser's inner loop.
const Eigen::Vector3d& point(const core::HexPoints& x, int i) { return x[static_cast<std::size_t>(i)]; }
using HexPointRefs = std::array<const Eigen::Vector3d*, 8>;
const Eigen::Vector3d& point(const HexPointRefs& x, int i) { return *x[static_cast<std::size_t>(i)]; }

template <class Points>
double corner_quality(const Points& x, int corner) {
  const auto& n = kHexCornerEdges[static_cast<std::size_t>(corner)];
  const Eigen::Vector3d& o = point(x, corner);
  const Eigen::Vector3d a = point(x, n[0]) - o, b = point(x, n[1]) - o, c = point(x, n[2]) - o;
  const Eigen::Vector3d bc = b.cross(c);
  const double det = a.dot(bc);
  const double la = a.squaredNorm(), lb = b.squaredNorm(), lc = c.squaredNorm();
  const double l = std::sqrt(la * lb * lc);
  if (!(l > 0)) return 0.0;
  const double sj = std::clamp(det / l, -1.0, 1.0);
  if (!(det > 0)) return sj;
  const double adj = bc.squaredNorm() + c.cross(a).squaredNorm() + a.cross(b).squaredNorm();
  const double kappa = std::sqrt((la + lb + lc) * adj) / det / 3.0;
  return std::min(sj, 3.0 / kappa);
}

// The corners of hex h with vertex v at `at` (by reference, no copies), and v's corner in it.
HexPointRefs hex_refs(const HexMesh& m, std::size_t h, int32_t v, const Eigen::Vector3d& at, int& k) {
  HexPointRefs P;
  const auto& hx = m.hexes[h];
  for (int c = 0; c < 8; ++c) {
    const int32_t w = hx[static_cast<std::size_t>(c)];
    if (w == v) k = c;
    P[static_cast<std::size_t>(c)] = w == v ? &at : &m.vertices[static_cast<std::size_t>(w)];
  }
  return P;
}

// Worst quality of the corners that v at `at` takes part in: in each of its hexes, its own corner and
// those of its three edge neighbours (the other four corners do not depend on v). The optimiser's and
// the move's inner loop.
double vertex_quality(const HexMesh& m, const Incidence& inc, int32_t v, const Eigen::Vector3d& at) {
  const auto s = static_cast<std::size_t>(v);
  double q = 2.0;
  for (int64_t i = inc.start[s]; i < inc.start[s + 1]; ++i) {
    int k = 0;
    const HexPointRefs P = hex_refs(m, static_cast<std::size_t>(inc.hex[static_cast<std::size_t>(i)]), v, at, k);
    q = std::min(q, corner_quality(P, k));
    for (int n : kHexCornerEdges[static_cast<std::size_t>(k)]) q = std::min(q, corner_quality(P, n));
  }
  return q;
}

// Splits `order` (vertices, in the order a serial loop would visit them) into batches that can each run
// in parallel and, run one after the other, give exactly the serial loop's result: a vertex's try reads
// the corners of its hexes and writes only itself (and those hexes' measures), so two tries commute
// unless the vertices share a hex; each vertex goes one batch after the last earlier vertex it shares a
// hex with. Returns the batches as lists of positions in `order`, each list increasing.
std::vector<std::vector<std::size_t>> conflict_free_batches(const HexMesh& m, const Incidence& inc,
                                                            const std::vector<std::size_t>& order) {
  thread_local std::vector<int32_t> level;  // batch of each listed vertex, -1 elsewhere (reset below)
  if (level.size() < m.vertices.size()) level.resize(m.vertices.size(), -1);
  std::vector<std::vector<std::size_t>> batches;
  for (std::size_t i = 0; i < order.size(); ++i) {
    const std::size_t v = order[i];
    int32_t b = 0;
    for (int64_t k = inc.start[v]; k < inc.start[v + 1]; ++k)
      for (int32_t w : m.hexes[static_cast<std::size_t>(inc.hex[static_cast<std::size_t>(k)])])
        b = std::max(b, level[static_cast<std::size_t>(w)] + 1);
    level[v] = b;
    if (static_cast<std::size_t>(b) == batches.size()) batches.emplace_back();
    batches[static_cast<std::size_t>(b)].push_back(i);
  }
  for (std::size_t v : order) level[v] = -1;
  return batches;
}

// f(i) for i in [0, order.size()): with `parallel`, batch by batch (conflict_free_batches), in parallel
// within a batch (small ones serially); otherwise in order. Cancellation is checked between the calls
// (every 16), so a cancel never interrupts a vertex's try.
template <class F>
void run_batches(const HexMesh& m, const Incidence& inc, const std::vector<std::size_t>& order, bool parallel,
                 core::ProgressMeter& meter, F&& f) {
  if (!parallel) {
    for (std::size_t i = 0; i < order.size(); ++i) {
      if (i % 16 == 0) meter.check_cancelled();
      f(i);
    }
    return;
  }
  for (const auto& b : conflict_free_batches(m, inc, order)) {
    meter.check_cancelled();
    if (b.size() < 64) {
      for (std::size_t i : b) f(i);
      continue;
    }
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, b.size(), 16), [&](const tbb::blocked_range<std::size_t>& r) {
      meter.check_cancelled();
      for (std::size_t k = r.begin(); k != r.end(); ++k) f(b[k]);
    });
  }
}

// Clears the flag of every vertex of v's hexes (a relaxed atomic store: two tries of one batch may
// clear the same neighbour's flag).
void clear_around(const HexMesh& m, const Incidence& inc, std::size_t v, std::vector<uint8_t>& flag) {
  for (int64_t i = inc.start[v]; i < inc.start[v + 1]; ++i)
    for (int32_t w : m.hexes[static_cast<std::size_t>(inc.hex[static_cast<std::size_t>(i)])])
      if (static_cast<std::size_t>(w) < flag.size()) std::atomic_ref<uint8_t>(flag[static_cast<std::size_t>(w)]).store(0, std::memory_order_relaxed);
}

class Optimizer {
 public:
  Optimizer(HexMesh& m, const OptimizeHexParams& p) : m_(m), p_(p), inc_(vertex_hexes(m)) {
    cos_feature_ = std::cos(p.feature_angle * 3.14159265358979323846 / 180.0);
    role_.assign(m.vertices.size(), Role::Unknown);
    hex_q_.resize(m.hexes.size());
    hex_sj_.resize(m.hexes.size());
    core::detail::for_each_index(m.hexes.size(), [this](std::size_t h) { measure(h); });
  }

  void run(OptimizeHexReport& r, core::ProgressMeter& meter) {
    r.scaled_jacobian_min_before = mesh_min_sj();
    r.below_target_before = below_target();
    // The vertices of hexes below target, worst first; a pass re-lists the vertices of hexes that are
    // still below target after it.
    std::vector<int32_t> hexes;
    for (std::size_t h = 0; h < m_.hexes.size(); ++h)
      if (hex_q_[h] < p_.target) hexes.push_back(static_cast<int32_t>(h));
    std::vector<uint8_t> listed(m_.vertices.size(), 0), stale(m_.vertices.size(), 0);
    for (int pass = 0; pass < p_.max_passes && !hexes.empty(); ++pass) {
      std::vector<std::pair<double, int32_t>> work;
      for (std::size_t i = 0; i < hexes.size(); ++i) {
        if (i % 4096 == 0) meter.check_cancelled();
        for (int32_t v : m_.hexes[static_cast<std::size_t>(hexes[i])]) {
          const auto s = static_cast<std::size_t>(v);
          if (listed[s] || !movable(v)) continue;
          listed[s] = 1;
          work.emplace_back(local(v, x(v)), v);
        }
      }
      for (const auto& w : work) listed[static_cast<std::size_t>(w.second)] = 0;
      if (work.empty()) break;
      std::sort(work.begin(), work.end());
      r.passes++;
      std::vector<std::size_t> order(work.size());
      for (std::size_t i = 0; i < work.size(); ++i) order[i] = static_cast<std::size_t>(work[i].second);
      std::atomic<int64_t> moved{0}, attempts{0}, skipped{0};
      run_batches(m_, inc_, order, p_.parallel, meter, [&](std::size_t i) {
        const int32_t v = work[i].second;
        // improve(v) depends only on the corners of v's hexes: after a try that did not move v and
        // with none of them moved since, it would fail again, so it is skipped (the result is the same).
        if (std::atomic_ref<uint8_t>(stale[static_cast<std::size_t>(v)]).load(std::memory_order_relaxed)) {
          skipped.fetch_add(1, std::memory_order_relaxed);
          return;
        }
        attempts.fetch_add(1, std::memory_order_relaxed);
        if (improve(v)) {
          moved.fetch_add(1, std::memory_order_relaxed);
          clear_around(m_, inc_, static_cast<std::size_t>(v), stale);
        } else {
          std::atomic_ref<uint8_t>(stale[static_cast<std::size_t>(v)]).store(1, std::memory_order_relaxed);
        }
      });
      r.attempts += attempts.load();
      r.skipped += skipped.load();
      r.moves += moved.load();
      meter.report(double(pass + 1) / p_.max_passes);
      if (moved.load() == 0) break;
      // Hexes still below target, among those touched by the vertices just worked on.
      std::vector<int32_t> next;
      std::vector<uint8_t> seen;
      for (const auto& w : work)
        for (int64_t i = inc_.start[static_cast<std::size_t>(w.second)]; i < inc_.start[static_cast<std::size_t>(w.second) + 1]; ++i) {
          const int32_t h = inc_.hex[static_cast<std::size_t>(i)];
          if (hex_q_[static_cast<std::size_t>(h)] < p_.target) next.push_back(h);
        }
      std::sort(next.begin(), next.end());
      next.erase(std::unique(next.begin(), next.end()), next.end());
      hexes.swap(next);
    }
    r.scaled_jacobian_min_after = mesh_min_sj();
    r.below_target_after = below_target();
    for (Role x : role_)
      if (x != Role::Unknown) (x == Role::Free ? r.free_vertices : x == Role::Surface ? r.surface_vertices : r.fixed_vertices)++;
  }

 private:
  HexMesh& m_;
  const OptimizeHexParams& p_;
  Incidence inc_;
  std::vector<Role> role_;  // Unknown until a vertex is first looked at
  std::unordered_map<int32_t, Eigen::Vector3d> normal_, origin_;  // surface vertices' normal and start
  std::vector<double> hex_q_;  // corner quality min(SJ, 3/κ) of each hex
  std::vector<double> hex_sj_;  // scaled Jacobian of each hex
  double cos_feature_ = 0;

  void measure(std::size_t h) {
    const core::HexPoints P = core::hex_points(m_, h);
    double q = 1.0, sj = 1.0;
    for (int c = 0; c < 8; ++c) {
      q = std::min(q, corner_quality(P, c));
      sj = std::min(sj, core::corner_scaled_jacobian(P, c));
    }
    hex_q_[h] = q;
    hex_sj_[h] = sj;
  }
  double mesh_min_sj() const {
    double q = 1.0;
    for (double x : hex_sj_) q = std::min(q, x);
    return q;
  }

  // The role of v, from the faces of its own hexes (a face of one of v's hexes that contains v is
  // shared, if at all, with another of v's hexes): free without material boundary faces, surface on
  // one material interface or boundary surface (with its unit normal, from one side), fixed where
  // several meet or on a crease (a boundary quad turned more than feature_angle from the normal).
  Role role(int32_t v) {
    const auto s = static_cast<std::size_t>(v);
    if (role_[s] != Role::Unknown) return role_[s];
    constexpr uint32_t kNone = 0xFFFFFFFFu;
    uint32_t surface = kNone;
    Role r = Role::Free;
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    std::array<Eigen::Vector3d, 64> quad_normals;
    std::size_t nq = 0;
    for (int64_t i = inc_.start[s]; i < inc_.start[s + 1] && r != Role::Fixed; ++i) {
      const auto h = static_cast<std::size_t>(inc_.hex[static_cast<std::size_t>(i)]);
      for (int f = 0; f < 6; ++f) {
        const auto q = core::hex_face(m_, h, f);
        if (std::find(q.begin(), q.end(), v) == q.end()) continue;
        uint32_t other = 65536u;  // outside
        for (int64_t j = inc_.start[s]; j < inc_.start[s + 1]; ++j) {
          const auto h2 = static_cast<std::size_t>(inc_.hex[static_cast<std::size_t>(j)]);
          if (h2 == h) continue;
          int shared = 0;
          for (int32_t w : q) shared += std::find(m_.hexes[h2].begin(), m_.hexes[h2].end(), w) != m_.hexes[h2].end();
          if (shared == 4) {
            other = m_.materials[h2];
            break;
          }
        }
        const uint32_t a = m_.materials[h];
        if (other == a) continue;
        const uint32_t key = std::min(a, other) * 65537u + std::max(a, other);
        if (surface != kNone && surface != key) {
          r = Role::Fixed;
          break;
        }
        surface = key;
        r = Role::Surface;
        auto X = [&](int k) -> const Eigen::Vector3d& { return m_.vertices[static_cast<std::size_t>(q[static_cast<std::size_t>(k)])]; };
        const Eigen::Vector3d n = (a < other ? 1.0 : -1.0) * (X(2) - X(0)).cross(X(3) - X(1));
        normal += n;
        if (nq < quad_normals.size()) quad_normals[nq++] = n;
      }
    }
    if (r == Role::Surface) {
      if (normal.norm() > 0) normal.normalize();
      else r = Role::Fixed;
      for (std::size_t k = 0; k < nq && r == Role::Surface; ++k)
        if (quad_normals[k].dot(normal) < cos_feature_ * quad_normals[k].norm()) r = Role::Fixed;
      if (r == Role::Surface) {
        normal_.emplace(v, normal);
        origin_.emplace(v, m_.vertices[s]);
      }
    }
    role_[s] = r;
    return r;
  }
  int64_t below_target() const {
    int64_t n = 0;
    for (double q : hex_q_) n += q < p_.target;
    return n;
  }
  Eigen::Vector3d& x(int32_t v) { return m_.vertices[static_cast<std::size_t>(v)]; }
  bool movable(int32_t v) {
    const Role r = role(v);
    return r == Role::Free || (r == Role::Surface && p_.move_surface);
  }

  // See vertex_quality.
  double local(int32_t v, const Eigen::Vector3d& at) const { return vertex_quality(m_, inc_, v, at); }

  // Keeps a surface vertex in its tangent plane and near where it started.
  bool admissible(int32_t v, Eigen::Vector3d& at, double edge) const {
    if (role_[static_cast<std::size_t>(v)] != Role::Surface) return true;
    const Eigen::Vector3d& o = origin_.at(v);
    const Eigen::Vector3d& n = normal_.at(v);
    const Eigen::Vector3d d = at - o;
    at = o + d - d.dot(n) * n;
    return (at - o).norm() <= p_.max_surface_move * edge;
  }
  Eigen::Vector3d project(int32_t v, const Eigen::Vector3d& d) const {
    if (role_[static_cast<std::size_t>(v)] != Role::Surface) return d;
    const Eigen::Vector3d& n = normal_.at(v);
    return d - d.dot(n) * n;
  }

  // Hill-climbs the worst corner quality around v: each round tries steps along the (forward-difference)
  // gradient of the worst corner, along the mean gradient of the nearly-worst ones and towards the
  // centroid of v's hexes, and keeps the best strict improvement.
  bool improve(int32_t v) {
    const auto s = static_cast<std::size_t>(v);
    const Eigen::Vector3d x_start = x(v);
    double q = local(v, x_start);
    if (q >= p_.target) return false;
    double edge = 1e300;
    const int64_t b = inc_.start[s], e = inc_.start[s + 1];
    for (int64_t i = b; i < e; ++i) {
      const auto h = static_cast<std::size_t>(inc_.hex[static_cast<std::size_t>(i)]);
      int k = 0;
      while (m_.hexes[h][static_cast<std::size_t>(k)] != v) ++k;
      for (int n : kHexCornerEdges[static_cast<std::size_t>(k)])
        edge = std::min(edge, (x(m_.hexes[h][static_cast<std::size_t>(n)]) - x_start).norm());
    }
    if (!(edge > 0)) return false;
    double step = p_.step * edge;
    for (int round = 0; round < p_.max_rounds && q < p_.target && step > 1e-4 * edge; ++round) {
      const Eigen::Vector3d x0 = x(v);
      std::array<Eigen::Vector3d, 3> dirs;
      gradients(v, x0, q, 1e-4 * edge, dirs[0], dirs[1]);
      Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
      for (int64_t i = b; i < e; ++i) {
        const auto P = core::hex_points(m_, static_cast<std::size_t>(inc_.hex[static_cast<std::size_t>(i)]));
        for (const auto& p : P) centroid += p / 8.0;
      }
      dirs[2] = project(v, centroid / static_cast<double>(e - b) - x0);
      double best = q;
      Eigen::Vector3d best_x = x0;
      for (int d = 0; d < 3; ++d) {
        Eigen::Vector3d dir = d < 2 ? project(v, dirs[static_cast<std::size_t>(d)]) : dirs[2];
        const double n = dir.norm();
        if (!(n > 0)) continue;
        dir *= (d < 2 ? step : std::min(step, n)) / n;
        for (double t : {2.0, 1.0, 0.5, 0.25, 0.1}) {
          Eigen::Vector3d at = x0 + t * dir;
          if (!admissible(v, at, edge)) continue;
          const double qa = local(v, at);
          if (qa > best + 1e-9) best = qa, best_x = at;
        }
      }
      if (best_x == x0) {
        step *= 0.3;
        continue;
      }
      step = std::max(step, (best_x - x0).norm());
      x(v) = best_x;
      q = best;
    }
    if (x(v) == x_start) return false;
    for (int64_t i = b; i < e; ++i) measure(static_cast<std::size_t>(inc_.hex[static_cast<std::size_t>(i)]));
    return true;
  }

  // Forward-difference gradients at x0 of the worst affected corner (worst) and the sum of the unit
  // gradients of the corners within 0.05 of it (active), both projected onto v's surface when it has one.
  void gradients(int32_t v, const Eigen::Vector3d& x0, double q0, double eps, Eigen::Vector3d& worst,
                 Eigen::Vector3d& active) {
    thread_local std::vector<double> base;  // scratch, one per thread (batches run in parallel)
    thread_local std::array<std::vector<double>, 3> probe;
    corners(v, x0, base);
    for (int a = 0; a < 3; ++a) corners(v, x0 + eps * Eigen::Vector3d::Unit(a), probe[static_cast<std::size_t>(a)]);
    worst.setZero();
    active.setZero();
    double lowest = 1e300;
    for (std::size_t c = 0; c < base.size(); ++c) {
      Eigen::Vector3d g;
      for (int a = 0; a < 3; ++a) g[a] = (probe[static_cast<std::size_t>(a)][c] - base[c]) / eps;
      g = project(v, g);
      if (base[c] < lowest) lowest = base[c], worst = g;
      if (base[c] <= q0 + 0.05 && g.norm() > 0) active += g.normalized();
    }
  }
  void corners(int32_t v, const Eigen::Vector3d& at, std::vector<double>& out) const {
    const auto s = static_cast<std::size_t>(v);
    out.clear();
    for (int64_t i = inc_.start[s]; i < inc_.start[s + 1]; ++i) {
      int k = 0;
      const HexPointRefs P = hex_refs(m_, static_cast<std::size_t>(inc_.hex[static_cast<std::size_t>(i)]), v, at, k);
      out.push_back(corner_quality(P, k));
      for (int n : kHexCornerEdges[static_cast<std::size_t>(k)]) out.push_back(corner_quality(P, n));
    }
  }
};

}  // namespace

void optimize_hex(HexMesh& mesh, const OptimizeHexParams& params, OptimizeHexReport* report, const Progress& progress) {
  const core::Stopwatch t0;
  core::ProgressMeter meter(progress);
  if (!(params.step > 0) || params.max_passes < 0 || params.max_rounds < 0 || !(params.max_surface_move >= 0))
    fail(ErrorKind::InvalidInput, "hex optimisation: step must be > 0, max_passes, max_rounds and max_surface_move >= 0");
  OptimizeHexReport r;
  Optimizer opt(mesh, params);
  meter.check_cancelled();
  opt.run(r, meter);
  meter.report(1);
  r.seconds = t0.seconds();
  if (report) *report = r;
}

namespace {

// The chunk of the volume guard's per-material sums (material_volumes.h: the summation order).
constexpr std::size_t kVolumeChunk = 32768;

// How the volume of `material` changes when vertex v goes to x (its hexes of that material).
double volume_change(const HexMesh& m, const Incidence& inc, std::size_t v, const Eigen::Vector3d& x, uint16_t material) {
  double d = 0;
  for (int64_t i = inc.start[v]; i < inc.start[v + 1]; ++i) {
    const auto h = static_cast<std::size_t>(inc.hex[static_cast<std::size_t>(i)]);
    if (m.materials[h] != material) continue;
    core::HexPoints P = core::hex_points(m, h);
    const double before = core::hex_volume(P);
    for (int k = 0; k < 8; ++k)
      if (static_cast<std::size_t>(m.hexes[h][static_cast<std::size_t>(k)]) == v) P[static_cast<std::size_t>(k)] = x;
    d += core::hex_volume(P) - before;
  }
  return d;
}

// The volume guard of move_towards (see optimize_hex.h): while a material's volume is off its value
// before the moves by more than max_volume_change, the moved vertices that took most of it (or gave most)
// go back towards their start, as far as their quality floor allows, until it is within half of that.
// Returns the number of vertices sent back.
template <class Local>
int64_t give_volume_back(HexMesh& mesh, const Incidence& inc, const std::vector<Eigen::Vector3d>& start,
                         const std::vector<Eigen::Vector3d>& targets, const std::vector<std::size_t>& todo,
                         std::vector<double>& reached, const std::vector<double>& want, const MoveTowardsParams& params,
                         const Local& local) {
  std::vector<double> now = core::hex_material_volumes(mesh, kVolumeChunk);
  int64_t returned = 0;
  for (int round = 0; round < 4; ++round) {
    bool off = false;
    for (uint16_t m : mesh.material_list()) {
      const double tol = params.max_volume_change * want[m];
      if (!(std::abs(now[m] - want[m]) > tol)) continue;
      off = true;
      const double sign = now[m] < want[m] ? 1.0 : -1.0;  // the way going back must change m
      std::vector<std::pair<double, std::size_t>> gain;  // what going all the way back gives m
      for (std::size_t v : todo)
        if (reached[v] > 0)
          if (const double g = sign * volume_change(mesh, inc, v, start[v], m); g > 0) gain.emplace_back(g, v);
      std::sort(gain.begin(), gain.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
      for (const auto& [g, v] : gain) {
        if (!(sign * (want[m] - now[m]) > 0.5 * tol)) break;
        const double floor = std::min(params.min_quality, local(v));
        const Eigen::Vector3d keep = mesh.vertices[v];
        for (double f : {0.0, 0.5 * reached[v]}) {
          const Eigen::Vector3d x = start[v] + f * (targets[v] - start[v]);
          std::array<double, 8> delta{};
          std::array<uint16_t, 8> mats{};
          int nm = 0;
          for (int64_t i = inc.start[v]; i < inc.start[v + 1]; ++i) {
            const uint16_t hm = mesh.materials[static_cast<std::size_t>(inc.hex[static_cast<std::size_t>(i)])];
            if (std::find(mats.begin(), mats.begin() + nm, hm) == mats.begin() + nm && nm < 8) mats[static_cast<std::size_t>(nm++)] = hm;
          }
          for (int k = 0; k < nm; ++k) delta[static_cast<std::size_t>(k)] = volume_change(mesh, inc, v, x, mats[static_cast<std::size_t>(k)]);
          mesh.vertices[v] = x;
          if (local(v) >= floor) {
            for (int k = 0; k < nm; ++k) now[mats[static_cast<std::size_t>(k)]] += delta[static_cast<std::size_t>(k)];
            reached[v] = f;
            ++returned;
            break;
          }
          mesh.vertices[v] = keep;
        }
      }
    }
    if (!off) break;
  }
  return returned;
}

}  // namespace

namespace {

// move_towards with the volume guard against `reference` (the volumes before the moves when null).
void move_towards_from(HexMesh& mesh, const std::vector<Eigen::Vector3d>& targets, const MoveTowardsParams& params,
                       MoveTowardsReport* report, const std::vector<double>* reference, core::ProgressMeter& meter) {
  const core::Stopwatch t0;
  HEWMESH_ASSERT(targets.size() <= mesh.vertices.size(), "more targets than vertices");
  MoveTowardsReport r;
  const Incidence inc = vertex_hexes(mesh);
  // Worst quality of the corners v takes part in (as Optimizer::local).
  auto local = [&](std::size_t v) {
    return vertex_quality(mesh, inc, static_cast<int32_t>(v), mesh.vertices[v]);
  };
  std::vector<Eigen::Vector3d> start(mesh.vertices.begin(), mesh.vertices.begin() + static_cast<std::ptrdiff_t>(targets.size()));
  std::vector<double> reached(targets.size(), 0.0);  // fraction of the way done
  std::vector<std::size_t> todo;
  for (std::size_t v = 0; v < targets.size(); ++v)
    if ((targets[v] - start[v]).squaredNorm() > 1e-24) todo.push_back(v);
  r.targets = static_cast<int64_t>(todo.size());
  const std::vector<double> volumes_before =
      params.max_volume_change > 0 ? (reference ? *reference : core::hex_material_volumes(mesh, kVolumeChunk)) : std::vector<double>();
  // Run in conflict-free batches (conflict_free_batches: the serial loop's result exactly).
  std::vector<uint8_t> stale(targets.size(), 0);
  for (int pass = 0; pass < params.max_passes; ++pass) {
    std::vector<std::size_t> order;
    for (std::size_t v : todo)
      if (reached[v] < 1.0) order.push_back(v);  // stale is read when v's turn comes (an earlier try may clear it)
    std::atomic<bool> any{false};
    run_batches(mesh, inc, order, params.parallel, meter, [&](std::size_t i) {
      const std::size_t v = order[i];
      // Skipped when a try failed and no corner of its hexes moved since (it would fail again).
      if (std::atomic_ref<uint8_t>(stale[v]).load(std::memory_order_relaxed)) return;
      const double floor = std::min(params.min_quality, local(v));
      const Eigen::Vector3d keep = mesh.vertices[v];
      bool moved = false;
      for (double f : {1.0, 0.75, 0.5, 0.25}) {
        if (f <= reached[v]) break;
        mesh.vertices[v] = start[v] + f * (targets[v] - start[v]);
        if (local(v) >= floor) {
          reached[v] = f;
          moved = true;
          break;
        }
        mesh.vertices[v] = keep;
      }
      if (moved) {
        any.store(true, std::memory_order_relaxed);
        clear_around(mesh, inc, v, stale);
      } else {
        std::atomic_ref<uint8_t>(stale[v]).store(1, std::memory_order_relaxed);
      }
    });
    if (!any.load()) break;
  }
  meter.check_cancelled();
  if (params.max_volume_change > 0)
    r.returned = give_volume_back(mesh, inc, start, targets, todo, reached, volumes_before, params, local);
  for (std::size_t v : todo) {
    if (reached[v] >= 1.0) r.reached++;
    else if (reached[v] > 0) r.partly++;
  }
  r.seconds = t0.seconds();
  if (report) *report = r;
}

}  // namespace

void move_towards(HexMesh& mesh, const std::vector<Eigen::Vector3d>& targets, const MoveTowardsParams& params,
                  MoveTowardsReport* report, const Progress& progress) {
  core::ProgressMeter meter(progress);
  move_towards_from(mesh, targets, params, report, nullptr, meter);
  meter.report(1);
}

void move_towards_in_rounds(HexMesh& mesh, const std::vector<Eigen::Vector3d>& targets, int rounds,
                            const MoveTowardsParams& params, MoveTowardsReport* report, const Progress& progress) {
  if (rounds <= 1) return move_towards(mesh, targets, params, report, progress);
  core::ProgressMeter meter(progress);
  const std::vector<Eigen::Vector3d> start(mesh.vertices.begin(), mesh.vertices.begin() + static_cast<std::ptrdiff_t>(targets.size()));
  std::vector<Eigen::Vector3d> t(targets.size());
  MoveTowardsReport sum;
  const std::vector<double> reference = params.max_volume_change > 0 ? core::hex_material_volumes(mesh, kVolumeChunk) : std::vector<double>();
  for (int k = 1; k <= rounds; ++k) {
    const double f = double(k) / double(rounds);
    for (std::size_t v = 0; v < t.size(); ++v) t[v] = start[v] + f * (targets[v] - start[v]);
    MoveTowardsReport r;
    move_towards_from(mesh, t, params, &r, &reference, meter);
    meter.report(f);
    sum.returned += r.returned;
    sum.seconds += r.seconds;
    sum.targets = r.targets, sum.reached = r.reached, sum.partly = r.partly;
  }
  if (report) *report = sum;
}

}  // namespace hewmesh::quality
