#include <hewmesh/error.h>
#include <hewmesh/mesh/hex_topology.h>
#include <hewmesh/quality/hex_quality.h>
#include <hewmesh/quality/optimize_hex.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>

namespace hewmesh::quality {
namespace {

enum class Role : uint8_t { Free, Surface, Fixed };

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

// Roles and, for surface vertices, the unit normal of their surface (area-weighted, from one side).
void classify(const HexMesh& m, double feature_angle, std::vector<Role>& role, std::vector<Eigen::Vector3d>& normal) {
  const auto nb = mesh::hex_face_neighbours(m);
  constexpr uint32_t kNone = 0xFFFFFFFFu;
  std::vector<uint32_t> surface(m.vertices.size(), kNone);  // the one surface key seen, or kNone
  role.assign(m.vertices.size(), Role::Free);
  normal.assign(m.vertices.size(), Eigen::Vector3d::Zero());
  for (std::size_t f = 0; f < nb.size(); ++f) {
    if (!mesh::is_material_boundary(m, nb, static_cast<int64_t>(f))) continue;
    const uint32_t a = m.materials[f / 6];
    const uint32_t b = nb[f] >= 0 ? m.materials[static_cast<std::size_t>(nb[f] / 6)] : 65536u;
    const uint32_t key = std::min(a, b) * 65537u + std::max(a, b);
    const auto q = mesh::hex_face(m, f / 6, static_cast<int>(f % 6));
    auto X = [&](int k) -> const Eigen::Vector3d& { return m.vertices[static_cast<std::size_t>(q[static_cast<std::size_t>(k)])]; };
    const Eigen::Vector3d n = (a < b ? 1.0 : -1.0) * (X(2) - X(0)).cross(X(3) - X(1));
    for (int32_t v : q) {
      const auto s = static_cast<std::size_t>(v);
      if (role[s] == Role::Fixed) continue;
      if (surface[s] == kNone || surface[s] == key) {
        surface[s] = key;
        role[s] = Role::Surface;
        normal[s] += n;
      } else {
        role[s] = Role::Fixed;
      }
    }
  }
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if (role[v] == Role::Surface) {
      if (normal[v].norm() > 0) normal[v].normalize();
      else role[v] = Role::Fixed;
    }
  // A surface vertex on a crease (a quad turned more than feature_angle from the vertex normal) stays.
  const double cos_feature = std::cos(feature_angle * 3.14159265358979323846 / 180.0);
  for (std::size_t f = 0; f < nb.size(); ++f) {
    if (!mesh::is_material_boundary(m, nb, static_cast<int64_t>(f))) continue;
    const uint32_t a = m.materials[f / 6];
    const uint32_t b = nb[f] >= 0 ? m.materials[static_cast<std::size_t>(nb[f] / 6)] : 65536u;
    const auto q = mesh::hex_face(m, f / 6, static_cast<int>(f % 6));
    auto X = [&](int k) -> const Eigen::Vector3d& { return m.vertices[static_cast<std::size_t>(q[static_cast<std::size_t>(k)])]; };
    const Eigen::Vector3d n = (a < b ? 1.0 : -1.0) * (X(2) - X(0)).cross(X(3) - X(1));
    for (int32_t v : q) {
      const auto s = static_cast<std::size_t>(v);
      if (role[s] == Role::Surface && n.dot(normal[s]) < cos_feature * n.norm()) role[s] = Role::Fixed;
    }
  }
}

// Corner quality min(SJ, 3/κ): the scaled Jacobian unless the corner is stretched so much that its
// condition number exceeds 3/SJ; ≥ 0.3 means SJ ≥ 0.3 and κ ≤ 10; ≤ 0 for an inverted corner.
double corner_quality(const HexPoints& x, int c) {
  const double sj = corner_scaled_jacobian(x, c);
  if (!(sj > 0)) return sj;
  return std::min(sj, 3.0 / corner_condition(x, c));
}

double hex_quality_of(const HexPoints& x) {
  double q = 1.0;
  for (int c = 0; c < 8; ++c) q = std::min(q, corner_quality(x, c));
  return q;
}

class Optimizer {
 public:
  Optimizer(HexMesh& m, const OptimizeHexParams& p) : m_(m), p_(p), inc_(vertex_hexes(m)) {
    classify(m, p.feature_angle, role_, normal_);
    origin_ = m.vertices;
    hex_q_.resize(m.hexes.size());
    for (std::size_t h = 0; h < m.hexes.size(); ++h) hex_q_[h] = hex_quality_of(hex_points(m, h));
  }

  void run(OptimizeHexReport& r) {
    for (Role x : role_) (x == Role::Free ? r.free_vertices : x == Role::Surface ? r.surface_vertices : r.fixed_vertices)++;
    r.scaled_jacobian_min_before = mesh_min_sj();
    r.below_target_before = below_target();
    // The vertices of hexes below target, worst first; a pass re-lists the vertices of hexes that are
    // still below target after it.
    std::vector<int32_t> hexes;
    for (std::size_t h = 0; h < m_.hexes.size(); ++h)
      if (hex_q_[h] < p_.target) hexes.push_back(static_cast<int32_t>(h));
    std::vector<uint8_t> listed(m_.vertices.size(), 0);
    for (int pass = 0; pass < p_.max_passes && !hexes.empty(); ++pass) {
      std::vector<std::pair<double, int32_t>> work;
      for (int32_t h : hexes)
        for (int32_t v : m_.hexes[static_cast<std::size_t>(h)]) {
          const auto s = static_cast<std::size_t>(v);
          if (listed[s] || !movable(v)) continue;
          listed[s] = 1;
          work.emplace_back(local(v, x(v)), v);
        }
      for (const auto& w : work) listed[static_cast<std::size_t>(w.second)] = 0;
      if (work.empty()) break;
      std::sort(work.begin(), work.end());
      r.passes++;
      int64_t moved = 0;
      for (const auto& [q0, v] : work) {
        r.attempts++;
        moved += improve(v);
      }
      r.moves += moved;
      if (moved == 0) break;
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
  }

 private:
  HexMesh& m_;
  const OptimizeHexParams& p_;
  Incidence inc_;
  std::vector<Role> role_;
  std::vector<Eigen::Vector3d> normal_, origin_;
  std::vector<double> hex_q_;  // corner quality min(SJ, 3/κ) of each hex

  double mesh_min_sj() const {
    double q = 1.0;
    for (std::size_t h = 0; h < m_.hexes.size(); ++h) q = std::min(q, hex_scaled_jacobian(hex_points(m_, h)));
    return q;
  }
  int64_t below_target() const {
    int64_t n = 0;
    for (double q : hex_q_) n += q < p_.target;
    return n;
  }
  Eigen::Vector3d& x(int32_t v) { return m_.vertices[static_cast<std::size_t>(v)]; }
  bool movable(int32_t v) const {
    const Role r = role_[static_cast<std::size_t>(v)];
    return r == Role::Free || (r == Role::Surface && p_.move_surface);
  }

  // Worst quality of the corners that v at `at` takes part in: in each of its hexes, its own corner and
  // those of its three edge neighbours (the other four corners do not depend on v).
  double local(int32_t v, const Eigen::Vector3d& at) const {
    const auto s = static_cast<std::size_t>(v);
    double q = 2.0;
    for (int64_t i = inc_.start[s]; i < inc_.start[s + 1]; ++i) {
      const auto h = static_cast<std::size_t>(inc_.hex[static_cast<std::size_t>(i)]);
      HexPoints P = hex_points(m_, h);
      int k = 0;
      while (m_.hexes[h][static_cast<std::size_t>(k)] != v) ++k;
      P[static_cast<std::size_t>(k)] = at;
      q = std::min(q, corner_quality(P, k));
      for (int n : kHexCornerEdges[static_cast<std::size_t>(k)]) q = std::min(q, corner_quality(P, n));
    }
    return q;
  }

  // Keeps a surface vertex in its tangent plane and near where it started.
  bool admissible(int32_t v, Eigen::Vector3d& at, double edge) const {
    const auto s = static_cast<std::size_t>(v);
    if (role_[s] != Role::Surface) return true;
    const Eigen::Vector3d d = at - origin_[s];
    at = origin_[s] + d - d.dot(normal_[s]) * normal_[s];
    return (at - origin_[s]).norm() <= p_.max_surface_move * edge;
  }
  Eigen::Vector3d project(int32_t v, const Eigen::Vector3d& d) const {
    const auto s = static_cast<std::size_t>(v);
    return role_[s] == Role::Surface ? Eigen::Vector3d(d - d.dot(normal_[s]) * normal_[s]) : d;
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
        const auto P = hex_points(m_, static_cast<std::size_t>(inc_.hex[static_cast<std::size_t>(i)]));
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
    for (int64_t i = b; i < e; ++i) {
      const auto h = static_cast<std::size_t>(inc_.hex[static_cast<std::size_t>(i)]);
      hex_q_[h] = hex_quality_of(hex_points(m_, h));
    }
    return true;
  }

  // Forward-difference gradients at x0 of the worst affected corner (worst) and the sum of the unit
  // gradients of the corners within 0.05 of it (active), both projected onto v's surface when it has one.
  void gradients(int32_t v, const Eigen::Vector3d& x0, double q0, double eps, Eigen::Vector3d& worst,
                 Eigen::Vector3d& active) {
    std::vector<double> base, probe[3];
    corners(v, x0, base);
    for (int a = 0; a < 3; ++a) corners(v, x0 + eps * Eigen::Vector3d::Unit(a), probe[a]);
    worst.setZero();
    active.setZero();
    double lowest = 1e300;
    for (std::size_t c = 0; c < base.size(); ++c) {
      Eigen::Vector3d g;
      for (int a = 0; a < 3; ++a) g[a] = (probe[a][c] - base[c]) / eps;
      g = project(v, g);
      if (base[c] < lowest) lowest = base[c], worst = g;
      if (base[c] <= q0 + 0.05 && g.norm() > 0) active += g.normalized();
    }
  }
  void corners(int32_t v, const Eigen::Vector3d& at, std::vector<double>& out) const {
    const auto s = static_cast<std::size_t>(v);
    out.clear();
    for (int64_t i = inc_.start[s]; i < inc_.start[s + 1]; ++i) {
      const auto h = static_cast<std::size_t>(inc_.hex[static_cast<std::size_t>(i)]);
      HexPoints P = hex_points(m_, h);
      int k = 0;
      while (m_.hexes[h][static_cast<std::size_t>(k)] != v) ++k;
      P[static_cast<std::size_t>(k)] = at;
      out.push_back(corner_quality(P, k));
      for (int n : kHexCornerEdges[static_cast<std::size_t>(k)]) out.push_back(corner_quality(P, n));
    }
  }
};

}  // namespace

void optimize_hex(HexMesh& mesh, const OptimizeHexParams& params, OptimizeHexReport* report) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!(params.step > 0) || params.max_passes < 0 || params.max_rounds < 0 || !(params.max_surface_move >= 0))
    fail(ErrorKind::InvalidInput, "hex optimisation: step must be > 0, max_passes, max_rounds and max_surface_move >= 0");
  OptimizeHexReport r;
  Optimizer opt(mesh, params);
  opt.run(r);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (report) *report = r;
}

void move_towards(HexMesh& mesh, const std::vector<Eigen::Vector3d>& targets, const MoveTowardsParams& params,
                  MoveTowardsReport* report) {
  const auto t0 = std::chrono::steady_clock::now();
  HEWMESH_ASSERT(targets.size() <= mesh.vertices.size(), "more targets than vertices");
  MoveTowardsReport r;
  const Incidence inc = vertex_hexes(mesh);
  auto local = [&](std::size_t v) {
    double q = 1.0;
    for (int64_t i = inc.start[v]; i < inc.start[v + 1]; ++i)
      q = std::min(q, hex_quality_of(hex_points(mesh, static_cast<std::size_t>(inc.hex[static_cast<std::size_t>(i)]))));
    return q;
  };
  std::vector<Eigen::Vector3d> start(mesh.vertices.begin(), mesh.vertices.begin() + static_cast<std::ptrdiff_t>(targets.size()));
  std::vector<double> reached(targets.size(), 0.0);  // fraction of the way done
  std::vector<std::size_t> todo;
  for (std::size_t v = 0; v < targets.size(); ++v)
    if ((targets[v] - start[v]).squaredNorm() > 1e-24) todo.push_back(v);
  r.targets = static_cast<int64_t>(todo.size());
  for (int pass = 0; pass < params.max_passes; ++pass) {
    bool any = false;
    for (std::size_t v : todo) {
      if (reached[v] >= 1.0) continue;
      const double floor = std::min(params.min_quality, local(v));
      const Eigen::Vector3d keep = mesh.vertices[v];
      for (double f : {1.0, 0.75, 0.5, 0.25}) {
        if (f <= reached[v]) break;
        mesh.vertices[v] = start[v] + f * (targets[v] - start[v]);
        if (local(v) >= floor) {
          reached[v] = f;
          any = true;
          break;
        }
        mesh.vertices[v] = keep;
      }
    }
    if (!any) break;
  }
  for (std::size_t v : todo) {
    if (reached[v] >= 1.0) r.reached++;
    else if (reached[v] > 0) r.partly++;
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (report) *report = r;
}

}  // namespace hewmesh::quality
