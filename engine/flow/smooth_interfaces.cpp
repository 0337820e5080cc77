#include <Eigen/Geometry>
#include <hewmesh/flow/smooth_interfaces.h>
#include <hewmesh/core/tet_connectivity.h>

#include <hewmesh/core/face_matching.h>

#include <hewmesh/flow/volume_correction.h>
#include <hewmesh/core/surface_intersections.h>
#include <hewmesh/core/tet_quality.h>
#include <hewmesh/core/progress_meter.h>
#include <hewmesh/core/stopwatch.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "../core/parallel.h"

namespace hewmesh::flow {

using Eigen::Vector3d;

double tet_volume(const TetMesh& m, std::size_t t) {
  const auto& q = m.tets[t];
  const Vector3d& a = m.vertices[static_cast<std::size_t>(q[0])];
  return (m.vertices[static_cast<std::size_t>(q[1])] - a)
             .dot((m.vertices[static_cast<std::size_t>(q[2])] - a).cross(m.vertices[static_cast<std::size_t>(q[3])] - a)) /
         6.0;
}

double InterfaceSmoothingReport::max_relative_volume_change() const {
  double w = 0;
  for (const auto& [mat, v0] : volume_before)
    if (v0 != 0 && volume_after.count(mat)) w = std::max(w, std::abs(volume_after.at(mat) - v0) / std::abs(v0));
  return w;
}

InterfaceSurface extract_interfaces(const TetMesh& m, const Progress& progress) {
  core::ProgressMeter meter(progress);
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
    const auto t = static_cast<std::size_t>(id / 4);
    const auto& lf = kTetFaces[static_cast<std::size_t>(id % 4)];
    return std::array<int32_t, 3>{m.tets[t][lf[0]], m.tets[t][lf[1]], m.tets[t][lf[2]]};
  };
  // Deterministic order: the interface faces in ascending order of their sorted vertices (the buckets in
  // order, cancellation checked between them).
  const auto buckets = [&](std::size_t n, const auto& f) {
    for (std::size_t b = 0; b < n; ++b) {
      if (b % 16384 == 0) meter.check_cancelled();
      f(b);
    }
  };
  core::match_faces<3>(m.vertices.size(), m.tets, kTetFaces, [&](int64_t first, int64_t second) {
    const uint16_t mat = m.materials[static_cast<std::size_t>(first / 4)];
    std::array<int32_t, 3> f;
    std::array<uint16_t, 2> pair;
    if (second < 0) {
      if (mat == 0) return;
      f = face_of(first), pair = {mat, 0};
    } else {
      const uint16_t other = m.materials[static_cast<std::size_t>(second / 4)];
      if (mat == other) return;
      f = face_of(mat > other ? first : second);
      pair = {std::max(mat, other), std::min(mat, other)};
    }
    out.surface.triangles.push_back({vertex(f[0]), vertex(f[1]), vertex(f[2])});
    out.surface.materials.push_back(pair);
  }, buckets);
  return out;
}

namespace {

// Vertex → incident tets and vertex → edge neighbours (CSR).
struct TetAdjacency {
  std::vector<int32_t> vt_offset, vt, vv_offset, vv;
};

// The vertex → tets half alone (cheap: two passes over the tets).
TetAdjacency vertex_tets(const TetMesh& m) {
  TetAdjacency a;
  const std::size_t nv = m.vertices.size();
  a.vt_offset.assign(nv + 1, 0);
  for (const auto& t : m.tets)
    for (int32_t v : t) ++a.vt_offset[static_cast<std::size_t>(v) + 1];
  for (std::size_t i = 0; i < nv; ++i) a.vt_offset[i + 1] += a.vt_offset[i];
  a.vt.resize(static_cast<std::size_t>(a.vt_offset[nv]));
  std::vector<int32_t> fill(a.vt_offset.begin(), a.vt_offset.end() - 1);
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (int32_t v : m.tets[t]) a.vt[static_cast<std::size_t>(fill[static_cast<std::size_t>(v)]++)] = static_cast<int32_t>(t);
  return a;
}

TetAdjacency tet_adjacency(const TetMesh& m) {
  TetAdjacency a = vertex_tets(m);
  const std::size_t nv = m.vertices.size();
  a.vv_offset.assign(nv + 1, 0);
  std::vector<int32_t> ring;
  for (std::size_t i = 0; i < nv; ++i) {
    ring.clear();
    for (int32_t k = a.vt_offset[i]; k < a.vt_offset[i + 1]; ++k)
      for (int32_t v : m.tets[static_cast<std::size_t>(a.vt[static_cast<std::size_t>(k)])])
        if (v != int32_t(i)) ring.push_back(v);
    std::sort(ring.begin(), ring.end());
    ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
    a.vv.insert(a.vv.end(), ring.begin(), ring.end());
    a.vv_offset[i + 1] = static_cast<int32_t>(a.vv.size());
  }
  return a;
}

// Would placing vertex i at p keep every incident tet above its floor?
bool acceptable(TetMesh& m, const TetAdjacency& a, std::size_t i, const Vector3d& p, const std::vector<double>& floor) {
  const Vector3d old = m.vertices[i];
  m.vertices[i] = p;
  bool ok = true;
  for (int32_t k = a.vt_offset[i]; k < a.vt_offset[i + 1] && ok; ++k) {
    const auto t = static_cast<std::size_t>(a.vt[static_cast<std::size_t>(k)]);
    ok = tet_volume(m, t) > floor[t];
  }
  m.vertices[i] = old;
  return ok;
}

// Tet t's volume with its vertices at the positions x (the input's).
double input_tet_volume(const TetMesh& m, const std::vector<Vector3d>& x, std::size_t t) {
  const auto& q = m.tets[t];
  const Vector3d& o = x[static_cast<std::size_t>(q[0])];
  return (x[static_cast<std::size_t>(q[1])] - o).dot((x[static_cast<std::size_t>(q[2])] - o).cross(x[static_cast<std::size_t>(q[3])] - o)) / 6.0;
}

// May vertex i move to p? Every incident tet that is positive stays positive, no non-positive one loses
// volume, and tet `target` gains some: a step that never undoes a repair elsewhere.
bool improves(TetMesh& m, const TetAdjacency& a, std::size_t i, const Vector3d& p, std::size_t target) {
  const Vector3d old = m.vertices[i];
  std::array<double, 64> before_small;
  const int32_t n = a.vt_offset[i + 1] - a.vt_offset[i];
  std::vector<double> before_big;
  double* before = n <= 64 ? before_small.data() : (before_big.resize(static_cast<std::size_t>(n)), before_big.data());
  double target_before = 0;
  for (int32_t k = 0; k < n; ++k) {
    const auto t = static_cast<std::size_t>(a.vt[static_cast<std::size_t>(a.vt_offset[i] + k)]);
    before[k] = tet_volume(m, t);
    if (t == target) target_before = before[k];
  }
  m.vertices[i] = p;
  bool ok = true;
  for (int32_t k = 0; k < n && ok; ++k) {
    const auto t = static_cast<std::size_t>(a.vt[static_cast<std::size_t>(a.vt_offset[i] + k)]);
    const double v = tet_volume(m, t);
    ok = before[k] > 0 ? v > 0 : v >= before[k];
    if (t == target) ok = ok && v > target_before;
  }
  m.vertices[i] = old;
  return ok;
}

// The guaranteed part of the repair: every vertex of a tet in `bad` (inverted, positive in the input)
// goes exactly to its input position, and the tets that this inverts are handled in the next round. The
// input is valid, so an inverted tet always has a vertex off its input position, each round puts at least
// one more vertex back, and the loop ends (at worst at the input mesh). Returns the vertices put back;
// `moved` (optional) collects them.
std::size_t revert_inverted(TetMesh& m, const TetAdjacency& a, const std::vector<Vector3d>& input, std::vector<int32_t> bad,
                            std::vector<std::size_t>* moved_out) {
  std::vector<uint8_t> seen(m.tets.size(), 0);
  std::size_t count = 0;
  while (!bad.empty()) {
    std::vector<std::size_t> moved;
    for (int32_t tt : bad)
      for (int32_t v : m.tets[static_cast<std::size_t>(tt)]) {
        const auto i = static_cast<std::size_t>(v);
        if (m.vertices[i] != input[i]) m.vertices[i] = input[i], moved.push_back(i), ++count;
      }
    bad.clear();
    for (std::size_t i : moved)
      for (int32_t k = a.vt_offset[i]; k < a.vt_offset[i + 1]; ++k) {
        const auto t = static_cast<std::size_t>(a.vt[static_cast<std::size_t>(k)]);
        if (!seen[t] && tet_volume(m, t) <= 0 && input_tet_volume(m, input, t) > 0) seen[t] = 1, bad.push_back(static_cast<int32_t>(t));
      }
    for (int32_t t : bad) seen[static_cast<std::size_t>(t)] = 0;
    if (moved_out) moved_out->insert(moved_out->end(), moved.begin(), moved.end());
  }
  return count;
}

// Puts the vertices of inverted tets back towards their input positions until no tet is inverted.
// Why a full revert is needed: a cluster of adjacent inverted tets can be unfixable one vertex at a time
// if every move must leave all of that vertex's tets positive: each vertex's pull-back is vetoed by a
// neighbour tet that another vertex inverts.
// 1. Gentle (a few passes): per vertex of an inverted tet, interior vertices first, the largest
//    remaining displacement d·2^-k (k = 1..8) that makes all its tets positive, else the exact input if
//    that is monotone (improves(): no positive tet inverts, no inverted tet loses volume).
// 2. Guaranteed: every vertex of a tet still inverted goes exactly to its input position; tets this
//    inverts are handled in the next round. The input is valid, so an inverted tet always has a vertex
//    off its input position, each round puts at least one more vertex back, and the loop ends (in the
//    worst case at the input mesh).
void repair_inverted(TetMesh& m, const TetAdjacency& a, const std::vector<Vector3d>& input,
                     const std::vector<uint8_t>& on_surface, SmoothInterfacesReport& r) {
  const std::vector<double> zero(m.tets.size(), 0.0);
  auto input_volume = [&](std::size_t t) { return input_tet_volume(m, input, t); };
  // Inverted tets that a repair can fix (a tet inverted in the input itself stays counted in r.inverted).
  std::vector<int32_t> bad;
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    if (tet_volume(m, t) <= 0 && input_volume(t) > 0) bad.push_back(static_cast<int32_t>(t));
  for (int pass = 0; pass < 4 && !bad.empty(); ++pass) {
    std::vector<int32_t> still;
    for (int32_t tt : bad) {
      const auto t = static_cast<std::size_t>(tt);
      for (int phase = 0; phase < 2 && tet_volume(m, t) <= 0; ++phase)
        for (int32_t v : m.tets[t]) {
          const auto i = static_cast<std::size_t>(v);
          if (bool(on_surface[i]) != bool(phase) || m.vertices[i] == input[i] || tet_volume(m, t) > 0) continue;
          Vector3d d = m.vertices[i] - input[i];
          bool done = false;
          for (int h = 0; h < 8 && !done; ++h) {
            d *= 0.5;
            if (acceptable(m, a, i, input[i] + d, zero)) m.vertices[i] = input[i] + d, done = true;
          }
          if (!done && improves(m, a, i, input[i], t)) m.vertices[i] = input[i], done = true;
          r.pulled_back += done;
        }
      if (tet_volume(m, t) <= 0) still.push_back(tt);
    }
    bad.swap(still);
  }
  r.reverted += revert_inverted(m, a, input, bad, nullptr);
  r.inverted = 0;
  for (std::size_t t = 0; t < m.tets.size(); ++t) r.inverted += tet_volume(m, t) <= 0;
}

// The centroid relaxation (the earlier default): Gauss–Seidel sweeps towards the edge neighbours'
// centroid, each move the largest of 5 halvings that keeps every incident tet above its floor.
void relax_centroid(TetMesh& m, const TetAdjacency& a, const std::vector<uint8_t>& on_surface, const std::vector<double>& floor0,
                    const SmoothInterfacesParams& p, SmoothInterfacesReport& r, core::ProgressMeter& meter) {
  std::vector<double> floor(m.tets.size());
  for (int sweep = 0; sweep < p.relax_sweeps; ++sweep) {
    meter.check_cancelled();
    meter.report(double(sweep) / p.relax_sweeps);
    for (std::size_t i = 0; i < m.vertices.size(); ++i) {
      if (on_surface[i] || a.vv_offset[i + 1] == a.vv_offset[i]) continue;
      Vector3d c = Vector3d::Zero();
      for (int32_t k = a.vv_offset[i]; k < a.vv_offset[i + 1]; ++k) c += m.vertices[static_cast<std::size_t>(a.vv[static_cast<std::size_t>(k)])];
      c /= double(a.vv_offset[i + 1] - a.vv_offset[i]);
      for (int32_t k = a.vt_offset[i]; k < a.vt_offset[i + 1]; ++k) {
        const auto t = static_cast<std::size_t>(a.vt[static_cast<std::size_t>(k)]);
        floor[t] = std::min(tet_volume(m, t), floor0[t]);
      }
      Vector3d d = c - m.vertices[i];
      bool moved = false;
      for (int h = 0; h < 5 && !moved; ++h, d *= 0.5)
        if (acceptable(m, a, i, m.vertices[i] + d, floor)) m.vertices[i] += d, moved = true;
      ++(moved ? r.interior_moves : r.interior_rejected);
    }
  }
}

// Harmonic extension of the interface displacement: the interior displacements u solve the graph
// Laplace equation Σ_j (u_i − u_j) = 0 over edge neighbours j, the surface vertices' displacements as
// Dirichlet data; matrix-free conjugate gradients (the system is SPD: every interior component touches
// a surface vertex or is left at 0). Returns the CG iterations.
int harmonic_displacement(const TetAdjacency& a, const std::vector<uint8_t>& on_surface, std::vector<Vector3d>& u,
                          int max_iterations, double tolerance, core::ProgressMeter& meter) {
  std::vector<int32_t> interior;
  for (std::size_t i = 0; i < on_surface.size(); ++i)
    if (!on_surface[i] && a.vv_offset[i + 1] > a.vv_offset[i]) interior.push_back(static_cast<int32_t>(i));
  const std::size_t n = interior.size(), nv = on_surface.size();
  if (n == 0) return 0;
  // (A x)_i = deg_i x_i − Σ_{j interior} x_j, on full-length arrays whose surface entries are 0.
  auto apply = [&](const std::vector<Vector3d>& x, std::vector<Vector3d>& y) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const tbb::blocked_range<std::size_t>& range) {
      for (std::size_t k = range.begin(); k < range.end(); ++k) {
        const auto i = static_cast<std::size_t>(interior[k]);
        Vector3d s = double(a.vv_offset[i + 1] - a.vv_offset[i]) * x[i];
        for (int32_t e = a.vv_offset[i]; e < a.vv_offset[i + 1]; ++e) s -= x[static_cast<std::size_t>(a.vv[static_cast<std::size_t>(e)])];
        y[i] = s;
      }
    });
  };
  auto dot = [&](const std::vector<Vector3d>& x, const std::vector<Vector3d>& y) {
    // Fixed chunks added in order, so the result does not depend on the schedule.
    Vector3d sum = Vector3d::Zero();
    core::detail::for_fixed_chunks<Vector3d>(
        n, 4096,
        [&](std::size_t b, std::size_t e, Vector3d& acc) {
          acc.setZero();
          for (std::size_t k = b; k < e; ++k) {
            const auto i = static_cast<std::size_t>(interior[k]);
            acc += x[i].cwiseProduct(y[i]);
          }
        },
        [&](const Vector3d& acc) { sum += acc; });
    return sum;
  };
  // b_i = Σ_{j surface} u_j; x starts at 0.
  std::vector<Vector3d> x(nv, Vector3d::Zero()), res(nv, Vector3d::Zero()), d(nv, Vector3d::Zero()), q(nv, Vector3d::Zero());
  for (std::size_t k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(interior[k]);
    for (int32_t e = a.vv_offset[i]; e < a.vv_offset[i + 1]; ++e) {
      const auto j = static_cast<std::size_t>(a.vv[static_cast<std::size_t>(e)]);
      if (on_surface[j]) res[i] += u[j];
    }
    d[i] = res[i];
  }
  Vector3d rr = dot(res, res);
  const double stop = tolerance * tolerance * std::max(rr.maxCoeff(), 1e-300);
  int it = 0;
  for (; it < max_iterations && rr.maxCoeff() > stop; ++it) {
    if (it % 16 == 0) meter.check_cancelled();
    apply(d, q);
    const Vector3d dq = dot(d, q);
    const Vector3d alpha = rr.cwiseQuotient(dq.cwiseMax(1e-300));
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& range) {
      for (std::size_t k = range.begin(); k < range.end(); ++k) {
        const auto i = static_cast<std::size_t>(interior[k]);
        x[i] += alpha.cwiseProduct(d[i]);
        res[i] -= alpha.cwiseProduct(q[i]);
      }
    });
    const Vector3d rr_new = dot(res, res);
    const Vector3d beta = rr_new.cwiseQuotient(rr.cwiseMax(1e-300));
    rr = rr_new;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& range) {
      for (std::size_t k = range.begin(); k < range.end(); ++k) {
        const auto i = static_cast<std::size_t>(interior[k]);
        d[i] = res[i] + beta.cwiseProduct(d[i]);
      }
    });
  }
  for (int32_t i : interior) u[static_cast<std::size_t>(i)] = x[static_cast<std::size_t>(i)];
  return it;
}

// Signed volume and Joe–Liu quality of tet t with vertex i at p (the others where they are).
double tet_volume_with(const TetMesh& m, std::size_t t, std::size_t i, const Vector3d& p, double* quality) {
  std::array<Vector3d, 4> x;
  for (int k = 0; k < 4; ++k) {
    const auto v = static_cast<std::size_t>(m.tets[t][static_cast<std::size_t>(k)]);
    x[static_cast<std::size_t>(k)] = v == i ? p : m.vertices[v];
  }
  if (quality) *quality = core::joe_liu(x[0], x[1], x[2], x[3]);
  return (x[1] - x[0]).dot((x[2] - x[0]).cross(x[3] - x[0])) / 6.0;
}

// Worst Joe–Liu of vertex i's tets with i at p, or −∞ where one ends at or below its floor.
double star_quality(const TetMesh& m, const TetAdjacency& a, std::size_t i, const Vector3d& p, const std::vector<double>& floor) {
  double worst = std::numeric_limits<double>::infinity();
  for (int32_t k = a.vt_offset[i]; k < a.vt_offset[i + 1]; ++k) {
    const auto t = static_cast<std::size_t>(a.vt[static_cast<std::size_t>(k)]);
    double q = 0;
    if (tet_volume_with(m, t, i, p, &q) <= floor[t]) return -std::numeric_limits<double>::infinity();
    worst = std::min(worst, q);
  }
  return worst;
}

// Greedy colouring of the interior vertices: no two of one colour share an edge, hence no tet, so a
// colour's moves are independent and run in parallel.
std::vector<std::vector<int32_t>> colour_interior(const TetAdjacency& a, const std::vector<uint8_t>& on_surface) {
  const std::size_t nv = on_surface.size();
  std::vector<int32_t> colour(nv, -1);
  std::vector<std::vector<int32_t>> classes;
  std::vector<int32_t> used;
  for (std::size_t i = 0; i < nv; ++i) {
    if (on_surface[i] || a.vv_offset[i + 1] == a.vv_offset[i]) continue;
    used.clear();
    for (int32_t e = a.vv_offset[i]; e < a.vv_offset[i + 1]; ++e) {
      const int32_t c = colour[static_cast<std::size_t>(a.vv[static_cast<std::size_t>(e)])];
      if (c >= 0) used.push_back(c);
    }
    std::sort(used.begin(), used.end());
    int32_t c = 0;
    for (int32_t u : used)
      if (u == c) ++c;
      else if (u > c) break;
    colour[i] = c;
    if (std::size_t(c) >= classes.size()) classes.resize(static_cast<std::size_t>(c) + 1);
    classes[static_cast<std::size_t>(c)].push_back(static_cast<int32_t>(i));
  }
  return classes;
}

// The mean of the edge neighbours.
Vector3d neighbour_centroid(const TetMesh& m, const TetAdjacency& a, std::size_t i) {
  Vector3d c = Vector3d::Zero();
  for (int32_t e = a.vv_offset[i]; e < a.vv_offset[i + 1]; ++e) c += m.vertices[static_cast<std::size_t>(a.vv[static_cast<std::size_t>(e)])];
  return c / double(a.vv_offset[i + 1] - a.vv_offset[i]);
}

// The mean over vertex i's tets of the apex that would make each tet regular on its face opposite i:
// that face's centroid plus sqrt(2/3) × its RMS edge length along its inward normal (kTetFaces are
// oriented outwards). Unlike the centroid, this keeps an apex off a flat ring of interface neighbours.
Vector3d ideal_apex_mean(const TetMesh& m, const TetAdjacency& a, std::size_t i) {
  Vector3d sum = Vector3d::Zero();
  int n = 0;
  for (int32_t k = a.vt_offset[i]; k < a.vt_offset[i + 1]; ++k) {
    const auto& q = m.tets[static_cast<std::size_t>(a.vt[static_cast<std::size_t>(k)])];
    int at = 0;
    while (static_cast<std::size_t>(q[static_cast<std::size_t>(at)]) != i) ++at;
    const auto& f = kTetFaces[static_cast<std::size_t>(at)];
    const Vector3d& x0 = m.vertices[static_cast<std::size_t>(q[static_cast<std::size_t>(f[0])])];
    const Vector3d& x1 = m.vertices[static_cast<std::size_t>(q[static_cast<std::size_t>(f[1])])];
    const Vector3d& x2 = m.vertices[static_cast<std::size_t>(q[static_cast<std::size_t>(f[2])])];
    const Vector3d nrm = (x1 - x0).cross(x2 - x0);
    const double len = nrm.norm();
    if (len <= 0) continue;
    const double edge = std::sqrt(((x1 - x0).squaredNorm() + (x2 - x1).squaredNorm() + (x0 - x2).squaredNorm()) / 3.0);
    sum += (x0 + x1 + x2) / 3.0 - std::sqrt(2.0 / 3.0) * edge * nrm / len;
    ++n;
  }
  return n ? Vector3d(sum / n) : m.vertices[i];
}

void quality_sweeps(TetMesh& m, const TetAdjacency& a, const std::vector<uint8_t>& on_surface, const std::vector<double>& floor0,
                    int sweeps, const SmoothInterfacesParams& p, SmoothInterfacesReport& r, core::ProgressMeter& meter);

// The harmonic relaxation: interior vertices go to input + harmonic extension of the interface
// displacement (a tet that this puts at or below its floor gets its interior vertices back, repeated until
// none is), then `relax_sweeps` quality-gated umbrella sweeps: an interior vertex moves towards its edge
// neighbours' centroid (the largest of 3 halvings) if its tets stay above their floors and its worst
// tet's Joe–Liu ends at least min(its value before, good_quality).
void relax_harmonic(TetMesh& m, const TetAdjacency& a, const std::vector<Vector3d>& input, const std::vector<uint8_t>& on_surface,
                    const std::vector<double>& floor0, const SmoothInterfacesParams& p, SmoothInterfacesReport& r,
                    core::ProgressMeter& meter) {
  const std::size_t nv = m.vertices.size();
  std::vector<double> floor(m.tets.size());
  for (std::size_t t = 0; t < m.tets.size(); ++t) floor[t] = std::min(tet_volume(m, t), floor0[t]);
  const std::vector<Vector3d> before = m.vertices;
  std::vector<Vector3d> u(nv, Vector3d::Zero());
  for (std::size_t i = 0; i < nv; ++i)
    if (on_surface[i]) u[i] = m.vertices[i] - input[i];
  r.harmonic_iterations = harmonic_displacement(a, on_surface, u, p.harmonic_max_iterations, p.harmonic_tolerance, meter);
  for (std::size_t i = 0; i < nv; ++i)
    if (!on_surface[i]) m.vertices[i] = input[i] + u[i];
  std::vector<int32_t> bad;
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    if (tet_volume(m, t) <= floor[t]) bad.push_back(static_cast<int32_t>(t));
  std::vector<uint8_t> seen(m.tets.size(), 0);
  while (!bad.empty()) {  // ends: with every interior vertex back, each tet is at its `before` volume ≥ floor
    std::vector<std::size_t> back;
    for (int32_t t : bad)
      for (int32_t v : m.tets[static_cast<std::size_t>(t)]) {
        const auto i = static_cast<std::size_t>(v);
        if (!on_surface[i] && m.vertices[i] != before[i]) m.vertices[i] = before[i], back.push_back(i), ++r.harmonic_reverted;
      }
    bad.clear();
    for (std::size_t i : back)
      for (int32_t k = a.vt_offset[i]; k < a.vt_offset[i + 1]; ++k) {
        const auto t = static_cast<std::size_t>(a.vt[static_cast<std::size_t>(k)]);
        if (!seen[t] && tet_volume(m, t) <= floor[t]) seen[t] = 1, bad.push_back(static_cast<int32_t>(t));
      }
    for (int32_t t : bad) seen[static_cast<std::size_t>(t)] = 0;
  }
  quality_sweeps(m, a, on_surface, floor0, p.relax_sweeps, p, r, meter);
}

// Quality-gated umbrella sweeps, parallel over a vertex colouring: an interior vertex moves towards its
// edge neighbours' centroid (the largest of 3 halvings) if its tets stay above min(their volume now,
// floor0) and its star's worst Joe–Liu ends at least min(its value before, p.good_quality).
void quality_sweeps(TetMesh& m, const TetAdjacency& a, const std::vector<uint8_t>& on_surface, const std::vector<double>& floor0,
                    int sweeps, const SmoothInterfacesParams& p, SmoothInterfacesReport& r, core::ProgressMeter& meter) {
  if (sweeps <= 0) return;
  std::vector<double> floor(m.tets.size());
  for (std::size_t t = 0; t < m.tets.size(); ++t) floor[t] = std::min(tet_volume(m, t), floor0[t]);
  const auto classes = colour_interior(a, on_surface);
  for (int sweep = 0; sweep < sweeps; ++sweep)
    for (const auto& cls : classes) {
      meter.check_cancelled();
      const auto [moves, rejected] = tbb::parallel_reduce(
          tbb::blocked_range<std::size_t>(0, cls.size(), 256), std::pair<std::size_t, std::size_t>{0, 0},
          [&](const tbb::blocked_range<std::size_t>& range, std::pair<std::size_t, std::size_t> acc) {
            for (std::size_t k = range.begin(); k < range.end(); ++k) {
              const auto i = static_cast<std::size_t>(cls[k]);
              const Vector3d c = p.umbrella_target == UmbrellaTarget::IdealApex ? ideal_apex_mean(m, a, i) : neighbour_centroid(m, a, i);
              const double q0 = std::min(star_quality(m, a, i, m.vertices[i], floor), p.good_quality);
              Vector3d d = c - m.vertices[i];
              bool moved = false;
              for (int h = 0; h < 3 && !moved; ++h, d *= 0.5)
                if (star_quality(m, a, i, m.vertices[i] + d, floor) >= q0) m.vertices[i] += d, moved = true;
              ++(moved ? acc.first : acc.second);
            }
            return acc;
          },
          [](auto l, auto rr) { return std::pair<std::size_t, std::size_t>{l.first + rr.first, l.second + rr.second}; });
      r.interior_moves += moves, r.interior_rejected += rejected;
    }
}

}  // namespace

void gated_interface_moves(TetMesh& m, const std::vector<Vector3d>& input, const std::vector<int32_t>& tet_vertex,
                           const std::vector<Vector3d>& target, const std::vector<uint8_t>& on_surface,
                           const SmoothInterfacesParams& p, SmoothInterfacesReport& r, const Progress& progress) {
  core::ProgressMeter meter(progress);
  const TetAdjacency a = tet_adjacency(m);
  std::vector<double> floor0(m.tets.size());
  for (std::size_t t = 0; t < m.tets.size(); ++t) floor0[t] = p.min_volume_fraction * std::max(input_tet_volume(m, input, t), 0.0);
  // The worst Joe–Liu of the tets around vertex v (<= 0 if one is flat or inverted).
  const auto worst = [&](std::size_t v) {
    double q = std::numeric_limits<double>::infinity();
    for (int32_t k = a.vt_offset[v]; k < a.vt_offset[v + 1]; ++k) {
      const auto& t = m.tets[static_cast<std::size_t>(a.vt[static_cast<std::size_t>(k)])];
      q = std::min(q, core::joe_liu_fast(m.vertices[static_cast<std::size_t>(t[0])], m.vertices[static_cast<std::size_t>(t[1])],
                                         m.vertices[static_cast<std::size_t>(t[2])], m.vertices[static_cast<std::size_t>(t[3])]));
    }
    return q;
  };
  SmoothInterfacesParams sweeps = p;
  sweeps.relax_sweeps = p.gate_sweeps;
  for (int round = 0; round < p.gate_rounds; ++round) {
    meter.check_cancelled();
    meter.report(double(round) / p.gate_rounds);
    for (std::size_t i = 0; i < tet_vertex.size(); ++i) {
      const auto v = static_cast<std::size_t>(tet_vertex[i]);
      Vector3d d = target[i] - m.vertices[v];
      if (d.squaredNorm() == 0) continue;
      const double need = std::min(worst(v), p.gate_joe_liu);
      const Vector3d from = m.vertices[v];
      bool moved = false;
      for (int h = 0; h < 4 && !moved; ++h, d *= 0.5) {
        m.vertices[v] = from + d;
        moved = worst(v) >= need && worst(v) > 0;
      }
      if (!moved) m.vertices[v] = from;
    }
    if (p.gate_sweeps > 0) relax_centroid(m, a, on_surface, floor0, sweeps, r, meter);
  }
  r.gate_short = 0;
  double sum2 = 0;
  r.gate_gap_max = 0;
  for (std::size_t i = 0; i < tet_vertex.size(); ++i) {
    const double gap = (target[i] - m.vertices[static_cast<std::size_t>(tet_vertex[i])]).norm();
    r.gate_short += gap > 0;
    sum2 += gap * gap;
    r.gate_gap_max = std::max(r.gate_gap_max, gap);
  }
  r.gate_gap_rms = tet_vertex.empty() ? 0.0 : std::sqrt(sum2 / static_cast<double>(tet_vertex.size()));
  meter.report(1);
}

void relax_interior(TetMesh& m, const std::vector<Vector3d>& input, const std::vector<uint8_t>& on_surface,
                    const SmoothInterfacesParams& p, SmoothInterfacesReport& r, const Progress& progress) {
  core::ProgressMeter meter(progress);
  const TetAdjacency a = tet_adjacency(m);
  meter.check_cancelled();
  std::vector<double> floor0(m.tets.size());
  for (std::size_t t = 0; t < m.tets.size(); ++t) floor0[t] = p.min_volume_fraction * std::max(input_tet_volume(m, input, t), 0.0);
  if (p.interior == InteriorRelax::Harmonic) relax_harmonic(m, a, input, on_surface, floor0, p, r, meter);
  else relax_centroid(m, a, on_surface, floor0, p, r, meter);
  quality_sweeps(m, a, on_surface, floor0, p.quality_sweeps, p, r, meter);
  meter.check_cancelled();
  repair_inverted(m, a, input, on_surface, r);
  meter.report(1);
}

std::size_t restore_tet_volumes(TetMesh& m, const InterfaceSurface& s, const std::vector<Vector3d>& input,
                                const SmoothInterfacesParams& p, const std::map<uint16_t, double>& target,
                                const std::vector<uint8_t>* frozen, const Progress& progress) {
  core::ProgressMeter meter(progress);
  SurfaceTopology topo = build_surface_topology(s.surface);
  if (frozen)  // held vertices neither move nor count in a patch's mass
    for (std::size_t i = 0; i < s.tet_vertex.size(); ++i)
      if ((*frozen)[static_cast<std::size_t>(s.tet_vertex[i])]) topo.free[i] = 0;
  if (topo.patch_pairs.empty()) return 0;
  const TetAdjacency a = tet_adjacency(m);
  std::map<uint16_t, double> goal;
  for (const auto& [mat, v] : target)
    if (mat != 0) goal[mat] = v;
  // As in the relaxation: no tet may end below min(its volume now, min_volume_fraction × its input
  // volume), and never at or below 0.
  std::vector<double> floor(m.tets.size(), 0.0);
  auto input_volume = [&](std::size_t t) { return input_tet_volume(m, input, t); };
  std::size_t moved = 0;
  std::vector<Vector3d> x(s.tet_vertex.size());
  for (int round = 0; round < 4; ++round) {
    meter.check_cancelled();
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = m.vertices[static_cast<std::size_t>(s.tet_vertex[i])];
    const std::vector<GhoVertexGeometry> geo = gho_vertex_pass(x, s.surface, topo);
    std::vector<double> G(topo.patch_pairs.size(), 0.0);
    for (std::size_t i = 0; i < x.size(); ++i)
      if (topo.free[i]) G[static_cast<std::size_t>(topo.patch[i])] += geo[i].mass;
    double worst = 0;
    const std::vector<double> off = core::volume_offsets(goal, core::tet_material_volume_map(m), G, topo.patch_pairs, &worst);
    if (worst < 1e-7) break;
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (!topo.free[i]) continue;
      const auto v = static_cast<std::size_t>(s.tet_vertex[i]);
      const Vector3d q = x[i] + off[static_cast<std::size_t>(topo.patch[i])] * geo[i].normal;
      for (int32_t k = a.vt_offset[v]; k < a.vt_offset[v + 1]; ++k) {
        const auto t = static_cast<std::size_t>(a.vt[static_cast<std::size_t>(k)]);
        floor[t] = std::max(0.0, std::min(tet_volume(m, t), p.min_volume_fraction * input_volume(t)));
      }
      if (acceptable(m, a, v, q, floor)) m.vertices[v] = q, ++moved;
    }
  }
  return moved;
}

namespace {

// Surface vertex → incident surface faces (CSR).
std::pair<std::vector<int32_t>, std::vector<int32_t>> vertex_faces(const SurfaceMesh& s) {
  std::vector<int32_t> off(s.vertices.size() + 1, 0), f;
  for (const auto& t : s.triangles)
    for (int32_t v : t) ++off[static_cast<std::size_t>(v) + 1];
  for (std::size_t i = 0; i < s.vertices.size(); ++i) off[i + 1] += off[i];
  f.resize(static_cast<std::size_t>(off.back()));
  std::vector<int32_t> fill(off.begin(), off.end() - 1);
  for (std::size_t k = 0; k < s.triangles.size(); ++k)
    for (int32_t v : s.triangles[k]) f[static_cast<std::size_t>(fill[static_cast<std::size_t>(v)]++)] = static_cast<int32_t>(k);
  return {off, f};
}

}  // namespace

std::size_t repair_surface_intersections(TetMesh& m, const InterfaceSurface& s, const std::vector<Vector3d>& input,
                                         const std::vector<uint8_t>* moved, SmoothInterfacesReport& r, std::vector<uint8_t>* touched,
                                         const Progress& progress) {
  const core::Stopwatch t0;
  core::ProgressMeter meter(progress);
  const std::size_t ns = s.tet_vertex.size(), nf = s.surface.triangles.size();
  auto tv = [&](std::size_t i) { return static_cast<std::size_t>(s.tet_vertex[i]); };
  std::vector<int32_t> surface_index(m.vertices.size(), -1);
  for (std::size_t i = 0; i < ns; ++i) surface_index[tv(i)] = static_cast<int32_t>(i);
  const auto [vf_offset, vf] = vertex_faces(s.surface);
  // Faces to test: all, or those with a vertex in `moved`.
  std::vector<uint8_t> active;
  auto activate = [&](std::size_t i) {  // i: a surface vertex
    for (int32_t k = vf_offset[i]; k < vf_offset[i + 1]; ++k) active[static_cast<std::size_t>(vf[static_cast<std::size_t>(k)])] = 1;
  };
  if (moved) {
    active.assign(nf, 0);
    for (std::size_t i = 0; i < ns; ++i)
      if ((*moved)[tv(i)]) activate(i);
  }
  if (touched) touched->assign(m.vertices.size(), 0);
  TetAdjacency a;  // built on the first repair round only
  std::vector<uint8_t> halvings(ns, 0);
  std::vector<Vector3d> x(ns);
  std::size_t changed_total = 0;
  for (bool first = true;; first = false) {
    meter.check_cancelled();
    for (std::size_t i = 0; i < ns; ++i) x[i] = m.vertices[tv(i)];
    const auto found = core::find_surface_intersections(x, s.surface.triangles, active.empty() ? nullptr : &active);
    if (first && !moved) r.intersections_found += found.count();
    r.surface_intersections = found.count();
    if (found.pairs.empty()) break;
    ++r.intersection_rounds;
    // Every vertex of an intersecting face: its displacement halved (up to kHalvings times), then undone.
    constexpr int kHalvings = 3;
    std::vector<std::size_t> changed;
    std::vector<uint8_t> done(ns, 0);
    for (const auto& pr : found.pairs)
      for (int32_t f : {pr.a, pr.b})
        for (int32_t v : s.surface.triangles[static_cast<std::size_t>(f)]) {
          const auto i = static_cast<std::size_t>(v), t = tv(i);
          if (done[i] || m.vertices[t] == input[t]) continue;
          done[i] = 1;
          if (halvings[i] < kHalvings) m.vertices[t] = input[t] + 0.5 * (m.vertices[t] - input[t]), ++halvings[i], ++r.intersection_halvings;
          else m.vertices[t] = input[t], ++r.intersection_reverted;
          changed.push_back(t);
        }
    if (changed.empty()) break;  // every intersecting face is at its input position: the input was not embedded
    // Tets the moves inverted: their vertices go exactly back (revert_inverted), which may move more
    // surface vertices, tested in the next round.
    if (a.vt_offset.empty()) a = vertex_tets(m);
    std::vector<int32_t> bad;
    for (std::size_t t : changed)
      for (int32_t k = a.vt_offset[t]; k < a.vt_offset[t + 1]; ++k) {
        const auto tt = static_cast<std::size_t>(a.vt[static_cast<std::size_t>(k)]);
        if (tet_volume(m, tt) <= 0 && input_tet_volume(m, input, tt) > 0) bad.push_back(static_cast<int32_t>(tt));
      }
    std::sort(bad.begin(), bad.end());
    bad.erase(std::unique(bad.begin(), bad.end()), bad.end());
    r.intersection_reverted += revert_inverted(m, a, input, bad, &changed);
    active.assign(nf, 0);
    for (std::size_t t : changed) {
      if (touched) (*touched)[t] = 1;
      if (surface_index[t] >= 0) activate(static_cast<std::size_t>(surface_index[t]));
    }
    changed_total += changed.size();
  }
  if (changed_total) {
    r.inverted = 0;
    for (std::size_t t = 0; t < m.tets.size(); ++t) r.inverted += tet_volume(m, t) <= 0;
  }
  r.intersection_seconds += t0.seconds();
  return changed_total;
}

SmoothInterfacesReport smooth_interfaces(TetMesh& mesh, const SmoothInterfacesParams& params, const Progress& progress) {
  return smooth_interfaces_with(
      mesh, params, [](SurfaceMesh& s, const GhoFlowParams& fp, const Progress& pr) { return smooth_surface(s, fp, pr); },
      progress);
}

}  // namespace hewmesh::flow
