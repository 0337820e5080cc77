#include <hewmesh/quality/vertex_roles.h>
#include <hewmesh/core/progress_meter.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <limits>
#include <tuple>

namespace hewmesh::quality {
namespace {

// The surface faces of the mesh with their material pairs (each interface face once).
std::vector<SurfaceTriangle> surface_faces(const core::TetConnectivity& mesh) {
  std::vector<SurfaceTriangle> out;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    if (!mesh.alive(static_cast<int32_t>(t))) continue;
    const auto& k = mesh.tets[t];
    const int32_t m = mesh.materials[t];
    for (const auto& lf : kTetFaces) {
      const std::array<int32_t, 3> f{k[static_cast<std::size_t>(lf[0])], k[static_cast<std::size_t>(lf[1])],
                                     k[static_cast<std::size_t>(lf[2])]};
      const int32_t u = mesh.face_neighbour(static_cast<int32_t>(t), f);
      if (u < 0) {
        out.push_back({f, m, core::kOutside});
      } else {
        const int32_t mu = mesh.materials[static_cast<std::size_t>(u)];
        if (mu > m) out.push_back({f, m, mu});  // recorded from the lower material's side
      }
    }
  }
  return out;
}

struct EdgeUse {
  int32_t lo, hi;
  int32_t ma, mb;
  bool operator<(const EdgeUse& o) const {
    return std::tie(lo, hi, ma, mb) < std::tie(o.lo, o.hi, o.ma, o.mb);
  }
};

}  // namespace

Eigen::Vector3d star_normal(const VertexRoles& roles, const std::vector<Eigen::Vector3d>& x, int32_t v) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  auto [b, e] = roles.star_of(v);
  for (const int32_t* s = b; s != e; ++s) {
    const auto& t = roles.triangles[static_cast<std::size_t>(*s)].v;
    const Eigen::Vector3d& p0 = x[static_cast<std::size_t>(t[0])];
    n += (x[static_cast<std::size_t>(t[1])] - p0).cross(x[static_cast<std::size_t>(t[2])] - p0);
  }
  return n;
}

void build_stars(VertexRoles& r, std::size_t nv) {
  r.star_offsets.assign(nv + 1, 0);
  for (const auto& tri : r.triangles)
    for (int32_t v : tri.v) r.star_offsets[static_cast<std::size_t>(v) + 1]++;
  for (std::size_t v = 0; v < nv; ++v) r.star_offsets[v + 1] += r.star_offsets[v];
  r.star.resize(static_cast<std::size_t>(r.star_offsets[nv]));
  std::vector<int32_t> fill(r.star_offsets.begin(), r.star_offsets.end() - 1);
  for (std::size_t i = 0; i < r.triangles.size(); ++i)
    for (int32_t v : r.triangles[i].v) r.star[static_cast<std::size_t>(fill[static_cast<std::size_t>(v)]++)] = static_cast<int32_t>(i);
}

VertexRoles classify_vertices(const core::TetConnectivity& mesh, const Progress& progress) {
  core::ProgressMeter meter(progress);
  VertexRoles r;
  const std::size_t nv = mesh.vertices.size();
  r.original = mesh.vertices;
  r.triangles = surface_faces(mesh);
  meter.check_cancelled();
  r.role.assign(nv, VertexRole::Interior);
  r.curve.assign(nv, {-1, -1});
  build_stars(r, nv);
  meter.check_cancelled();
  // Feature edges: surface edges seen with two or more pairs, or by other than two faces of one pair.
  std::vector<EdgeUse> uses;
  uses.reserve(r.triangles.size() * 3);
  for (const auto& tri : r.triangles)
    for (int e = 0; e < 3; ++e) {
      const int32_t x = tri.v[static_cast<std::size_t>(e)], y = tri.v[static_cast<std::size_t>((e + 1) % 3)];
      uses.push_back({std::min(x, y), std::max(x, y), tri.material_a, tri.material_b});
    }
  std::sort(uses.begin(), uses.end());
  meter.check_cancelled();
  std::vector<std::vector<int32_t>> feature_nbrs(nv);
  for (std::size_t i = 0; i < uses.size();) {
    std::size_t j = i;
    bool several_pairs = false;
    while (j < uses.size() && uses[j].lo == uses[i].lo && uses[j].hi == uses[i].hi) {
      if (uses[j].ma != uses[i].ma || uses[j].mb != uses[i].mb) several_pairs = true;
      ++j;
    }
    if (several_pairs || j - i != 2) {
      feature_nbrs[static_cast<std::size_t>(uses[i].lo)].push_back(uses[i].hi);
      feature_nbrs[static_cast<std::size_t>(uses[i].hi)].push_back(uses[i].lo);
    }
    i = j;
  }
  for (std::size_t v = 0; v < nv; ++v) {
    auto [b, e] = r.star_of(static_cast<int32_t>(v));
    if (b == e) continue;
    bool one_pair = true;
    for (const int32_t* s = b; s != e; ++s)
      if (r.triangles[static_cast<std::size_t>(*s)].material_a != r.triangles[static_cast<std::size_t>(*b)].material_a ||
          r.triangles[static_cast<std::size_t>(*s)].material_b != r.triangles[static_cast<std::size_t>(*b)].material_b)
        one_pair = false;
    const auto& fn = feature_nbrs[v];
    if (fn.empty() && one_pair) {
      r.role[v] = VertexRole::Surface;
    } else if (fn.size() == 2) {
      r.role[v] = VertexRole::Curve;
      r.curve[v] = {fn[0], fn[1]};
    } else {
      r.role[v] = VertexRole::Corner;
    }
  }
  for (VertexRole role : r.role) r.counts[static_cast<int>(role)]++;
  return r;
}

void add_interior_vertex(VertexRoles& r, const Eigen::Vector3d& x) {
  r.role.push_back(VertexRole::Interior);
  r.original.push_back(x);
  r.curve.push_back({-1, -1});
  r.star_offsets.push_back(r.star_offsets.back());
  if (!r.shift.empty()) r.shift.push_back(Eigen::Vector3d::Zero());
  r.counts[0]++;
}

void remove_last_interior(VertexRoles& r) {
  r.role.pop_back();
  r.original.pop_back();
  r.curve.pop_back();
  r.star_offsets.pop_back();
  if (!r.shift.empty()) r.shift.pop_back();
  r.counts[0]--;
}

Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& x, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                          const Eigen::Vector3d& c) {
  // Voronoi regions of the vertices, edges and face (Ericson, Real-Time Collision Detection, 5.1.5).
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = x - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = x - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Eigen::Vector3d cp = x - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double denom = va + vb + vc;
  if (!(denom > 0)) return a;  // degenerate triangle
  return a + ab * (vb / denom) + ac * (vc / denom);
}

static Eigen::Vector3d closest_on_segment(const Eigen::Vector3d& x, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double l2 = ab.squaredNorm();
  if (l2 <= 0) return a;
  return a + ab * std::clamp((x - a).dot(ab) / l2, 0.0, 1.0);
}

Eigen::Vector3d constrain_position(const VertexRoles& roles, int32_t v, const Eigen::Vector3d& x) {
  const auto vi = static_cast<std::size_t>(v);
  switch (roles.role[vi]) {
    case VertexRole::Interior:
      return x;
    case VertexRole::Corner:
      return roles.original[vi];
    case VertexRole::Curve: {
      // As for a surface vertex: the original segments translated by the shift.
      const Eigen::Vector3d shift = roles.shift.empty() ? Eigen::Vector3d::Zero() : roles.shift[vi];
      const Eigen::Vector3d y = x - shift;
      const Eigen::Vector3d& o = roles.original[vi];
      const Eigen::Vector3d p = closest_on_segment(y, o, roles.original[static_cast<std::size_t>(roles.curve[vi][0])]);
      const Eigen::Vector3d q = closest_on_segment(y, o, roles.original[static_cast<std::size_t>(roles.curve[vi][1])]);
      return ((p - y).squaredNorm() <= (q - y).squaredNorm() ? p : q) + shift;
    }
    case VertexRole::Surface: {
      // Project x − shift onto the original star, then shift back (the star translated by the shift).
      const Eigen::Vector3d shift = roles.shift.empty() ? Eigen::Vector3d::Zero() : roles.shift[vi];
      const Eigen::Vector3d y = x - shift;
      Eigen::Vector3d best = roles.original[vi];
      double bd = std::numeric_limits<double>::infinity();
      auto [b, e] = roles.star_of(v);
      for (const int32_t* s = b; s != e; ++s) {
        const auto& tri = roles.triangles[static_cast<std::size_t>(*s)].v;
        const Eigen::Vector3d p = closest_point_on_triangle(y, roles.original[static_cast<std::size_t>(tri[0])],
                                                            roles.original[static_cast<std::size_t>(tri[1])],
                                                            roles.original[static_cast<std::size_t>(tri[2])]);
        const double d = (p - y).squaredNorm();
        if (d < bd) {
          bd = d;
          best = p;
        }
      }
      return best + shift;
    }
  }
  return x;
}

}  // namespace hewmesh::quality
