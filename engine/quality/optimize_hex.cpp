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

class Optimizer {
 public:
  Optimizer(HexMesh& m, const OptimizeHexParams& p) : m_(m), p_(p), inc_(vertex_hexes(m)) {
    classify(m, p.feature_angle, role_, normal_);
    origin_ = m.vertices;
    hex_q_.resize(m.hexes.size());
    for (std::size_t h = 0; h < m.hexes.size(); ++h) hex_q_[h] = hex_scaled_jacobian(hex_points(m, h));
  }

  void run(OptimizeHexReport& r) {
    for (Role x : role_) (x == Role::Free ? r.free_vertices : x == Role::Surface ? r.surface_vertices : r.fixed_vertices)++;
    r.scaled_jacobian_min_before = mesh_min();
    r.below_target_before = below_target();
    for (int pass = 0; pass < p_.max_passes; ++pass) {
      std::vector<std::pair<double, int32_t>> work;
      std::vector<uint8_t> listed(m_.vertices.size(), 0);
      for (std::size_t h = 0; h < m_.hexes.size(); ++h) {
        if (hex_q_[h] >= p_.target) continue;
        for (int32_t v : m_.hexes[h]) {
          const auto s = static_cast<std::size_t>(v);
          if (listed[s] || role_[s] == Role::Fixed || (role_[s] == Role::Surface && !p_.move_surface)) continue;
          listed[s] = 1;
          work.emplace_back(local(v), v);
        }
      }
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
    }
    r.scaled_jacobian_min_after = mesh_min();
    r.below_target_after = below_target();
  }

 private:
  HexMesh& m_;
  const OptimizeHexParams& p_;
  Incidence inc_;
  std::vector<Role> role_;
  std::vector<Eigen::Vector3d> normal_, origin_;
  std::vector<double> hex_q_;

  double mesh_min() const {
    double q = 1.0;
    for (double x : hex_q_) q = std::min(q, x);
    return q;
  }
  int64_t below_target() const {
    int64_t n = 0;
    for (double x : hex_q_) n += x < p_.target;
    return n;
  }
  Eigen::Vector3d& x(int32_t v) { return m_.vertices[static_cast<std::size_t>(v)]; }

  // Worst scaled Jacobian over the vertex's hexes at its current position.
  double local(int32_t v) const {
    double q = 1.0;
    for (int64_t i = inc_.start[static_cast<std::size_t>(v)]; i < inc_.start[static_cast<std::size_t>(v) + 1]; ++i)
      q = std::min(q, hex_scaled_jacobian(hex_points(m_, static_cast<std::size_t>(inc_.hex[static_cast<std::size_t>(i)]))));
    return q;
  }
  double local_at(int32_t v, const Eigen::Vector3d& at) {
    const Eigen::Vector3d keep = x(v);
    x(v) = at;
    const double q = local(v);
    x(v) = keep;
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

  bool improve(int32_t v) {
    const auto s = static_cast<std::size_t>(v);
    const Eigen::Vector3d x0 = x(v);
    const double q0 = local(v);
    if (q0 >= p_.target) return false;
    double edge = 1e300;
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    const int64_t b = inc_.start[s], e = inc_.start[s + 1];
    for (int64_t i = b; i < e; ++i) {
      const auto h = static_cast<std::size_t>(inc_.hex[static_cast<std::size_t>(i)]);
      const auto P = hex_points(m_, h);
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (int k = 0; k < 8; ++k) {
        c += P[static_cast<std::size_t>(k)];
        if (m_.hexes[h][static_cast<std::size_t>(k)] == v)
          for (int n : kHexCornerEdges[static_cast<std::size_t>(k)]) edge = std::min(edge, (P[static_cast<std::size_t>(n)] - x0).norm());
      }
      centroid += c / 8.0;
    }
    centroid /= static_cast<double>(e - b);
    if (!(edge > 0)) return false;
    // Gradient of the worst corner by forward differences.
    Eigen::Vector3d g;
    const double eps = 1e-4 * edge;
    for (int a = 0; a < 3; ++a) g[a] = (local_at(v, x0 + eps * Eigen::Vector3d::Unit(a)) - q0) / eps;
    g = project(v, g);
    std::array<Eigen::Vector3d, 2> dirs{g.norm() > 0 ? Eigen::Vector3d(g.normalized() * p_.step * edge) : Eigen::Vector3d::Zero(),
                                        project(v, centroid - x0)};
    double best = q0;
    Eigen::Vector3d best_x = x0;
    for (const auto& d : dirs) {
      if (d.squaredNorm() == 0) continue;
      for (double t : {1.0, 0.5, 0.2, 0.05}) {
        Eigen::Vector3d at = x0 + t * d;
        if (!admissible(v, at, edge)) continue;
        const double q = local_at(v, at);
        if (q > best + 1e-9) best = q, best_x = at;
      }
    }
    if (best_x == x0) return false;
    x(v) = best_x;
    for (int64_t i = b; i < e; ++i) {
      const auto h = static_cast<std::size_t>(inc_.hex[static_cast<std::size_t>(i)]);
      hex_q_[h] = hex_scaled_jacobian(hex_points(m_, h));
    }
    return true;
  }
};

}  // namespace

void optimize_hex(HexMesh& mesh, const OptimizeHexParams& params, OptimizeHexReport* report) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!(params.step > 0) || params.max_passes < 0 || !(params.max_surface_move >= 0))
    fail(ErrorKind::InvalidInput, "hex optimisation: step must be > 0, max_passes and max_surface_move >= 0");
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
      q = std::min(q, hex_scaled_jacobian(hex_points(mesh, static_cast<std::size_t>(inc.hex[static_cast<std::size_t>(i)]))));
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
      const double floor = std::min(params.min_scaled_jacobian, local(v));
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
