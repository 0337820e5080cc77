#include <hewmesh/error.h>
#include <hewmesh/quality/tet_submesh.h>

#include <algorithm>
#include <string>

namespace hewmesh::quality {

std::vector<int32_t> vertex_tet_counts(const TetMesh& whole) {
  std::vector<int32_t> counts(whole.vertices.size(), 0);
  for (const auto& t : whole.tets)
    for (int32_t v : t) counts[static_cast<std::size_t>(v)]++;
  return counts;
}

TetSubmesh extract_submesh(const TetMesh& whole, const VertexRoles& roles, const std::vector<int32_t>& tet_counts,
                           std::vector<int32_t> tets) {
  TetSubmesh s;
  s.tets = std::move(tets);
  std::vector<int32_t> to_local(whole.vertices.size(), -1);
  std::vector<int32_t> local_counts;
  s.mesh.tets.reserve(s.tets.size());
  s.mesh.materials.reserve(s.tets.size());
  for (int32_t t : s.tets) {
    std::array<int32_t, 4> k = whole.tets[static_cast<std::size_t>(t)];
    for (int32_t& v : k) {
      int32_t& l = to_local[static_cast<std::size_t>(v)];
      if (l < 0) {
        l = static_cast<int32_t>(s.to_global.size());
        s.to_global.push_back(v);
        local_counts.push_back(0);
      }
      local_counts[static_cast<std::size_t>(l)]++;
      v = l;
    }
    s.mesh.tets.push_back(k);
    s.mesh.materials.push_back(whole.materials[static_cast<std::size_t>(t)]);
  }
  const std::size_t n = s.to_global.size();
  VertexRoles& r = s.roles;
  s.mesh.vertices.resize(n);
  r.role.resize(n);
  r.original.resize(n);
  r.curve.assign(n, {-1, -1});
  r.locked.assign(n, 0);
  if (!roles.shift.empty()) r.shift.resize(n);
  const auto local = [&](int32_t g) { return g < 0 ? -1 : to_local[static_cast<std::size_t>(g)]; };
  for (std::size_t l = 0; l < n; ++l) {
    const auto g = static_cast<std::size_t>(s.to_global[l]);
    s.mesh.vertices[l] = whole.vertices[g];
    r.original[l] = roles.original[g];
    if (!roles.shift.empty()) r.shift[l] = roles.shift[g];
    r.role[l] = roles.role[g];
    if (local_counts[l] < tet_counts[g]) {
      r.locked[l] = 1;
      r.role[l] = VertexRole::Corner;
      ++s.locked;
    } else if (r.role[l] == VertexRole::Curve) {
      r.curve[l] = {local(roles.curve[g][0]), local(roles.curve[g][1])};
      if (r.curve[l][0] < 0 || r.curve[l][1] < 0)
        fail(ErrorKind::Internal, "extract_submesh: an unlocked curve vertex has a curve neighbour outside the part");
    }
  }
  // The surface triangles with all three vertices in the part, in the order of the whole mesh's.
  std::vector<int32_t> tris;
  for (std::size_t l = 0; l < n; ++l) {
    auto [b, e] = roles.star_of(s.to_global[l]);
    for (const int32_t* i = b; i != e; ++i) {
      const auto& tri = roles.triangles[static_cast<std::size_t>(*i)].v;
      if (local(tri[0]) >= 0 && local(tri[1]) >= 0 && local(tri[2]) >= 0) tris.push_back(*i);
    }
  }
  std::sort(tris.begin(), tris.end());
  tris.erase(std::unique(tris.begin(), tris.end()), tris.end());
  r.triangles.reserve(tris.size());
  for (int32_t i : tris) {
    SurfaceTriangle tri = roles.triangles[static_cast<std::size_t>(i)];
    for (int32_t& v : tri.v) v = local(v);
    r.triangles.push_back(tri);
  }
  build_stars(r, n);
  // The caps whose faces lie in the part, in the whole mesh's order.
  std::vector<std::pair<int32_t, int32_t>> entries;  // (global cap, local vertex)
  for (std::size_t l = 0; l < n; ++l) {
    const int32_t g = s.to_global[l];
    for (auto it = std::lower_bound(roles.cap_vertices.begin(), roles.cap_vertices.end(), std::pair<int32_t, int32_t>{g, -1});
         it != roles.cap_vertices.end() && it->first == g; ++it)
      entries.push_back({it->second, static_cast<int32_t>(l)});
  }
  std::sort(entries.begin(), entries.end());
  std::vector<int32_t> cap_index;  // global cap -> local, for the caps taken
  for (std::size_t i = 0; i < entries.size();) {
    const int32_t c = entries[i].first;
    std::size_t j = i;
    while (j < entries.size() && entries[j].first == c) ++j;
    VertexRoles::Cap cap = roles.caps[static_cast<std::size_t>(c)];
    bool inside = true;
    for (auto* faces : {&cap.removed, &cap.exposed})
      for (auto& f : *faces)
        for (int32_t& v : f) {
          v = local(v);
          inside = inside && v >= 0;
        }
    if (inside) {
      const auto index = static_cast<int32_t>(r.caps.size());
      r.caps.push_back(cap);
      for (std::size_t k = i; k < j; ++k) r.cap_vertices.push_back({entries[k].second, index});
    }
    i = j;
  }
  std::sort(r.cap_vertices.begin(), r.cap_vertices.end());
  s.inherited_caps = r.caps.size();
  for (VertexRole role : r.role) r.counts[static_cast<int>(role)]++;
  return s;
}

void splice_submeshes(TetMesh& whole, VertexRoles& roles, const std::vector<TetSubmesh>& parts) {
  std::vector<char> taken(whole.tets.size(), 0);
  for (const auto& p : parts)
    for (int32_t t : p.tets) {
      if (taken[static_cast<std::size_t>(t)])
        fail(ErrorKind::Internal, "splice_submeshes: tet " + std::to_string(t) + " is in two parts");
      taken[static_cast<std::size_t>(t)] = 1;
    }
  TetMesh out;
  out.vertices = std::move(whole.vertices);
  for (std::size_t t = 0; t < whole.tets.size(); ++t)
    if (!taken[t]) {
      out.tets.push_back(whole.tets[t]);
      out.materials.push_back(whole.materials[t]);
    }
  for (const auto& p : parts) {
    const VertexRoles& r = p.roles;
    const std::size_t n_in = p.to_global.size();
    std::vector<int32_t> to_global = p.to_global;
    for (std::size_t l = 0; l < p.mesh.vertices.size(); ++l) {
      if (l < n_in) {
        const auto g = static_cast<std::size_t>(to_global[l]);
        if (r.locked[l]) {
          if (p.mesh.vertices[l] != out.vertices[g])
            fail(ErrorKind::Internal, "splice_submeshes: locked vertex " + std::to_string(g) + " moved");
          continue;
        }
        out.vertices[g] = p.mesh.vertices[l];
        if (!r.shift.empty()) {
          if (roles.shift.empty()) roles.shift.assign(roles.role.size(), Eigen::Vector3d::Zero());
          roles.shift[g] = r.shift[l];
        }
        continue;
      }
      if (r.role[l] != VertexRole::Interior)
        fail(ErrorKind::Internal, "splice_submeshes: a vertex added in a part is not interior");
      to_global.push_back(static_cast<int32_t>(out.vertices.size()));
      out.vertices.push_back(p.mesh.vertices[l]);
      add_interior_vertex(roles, r.original[l]);
      if (!r.shift.empty()) {
        if (roles.shift.size() != roles.role.size()) roles.shift.resize(roles.role.size(), Eigen::Vector3d::Zero());
        roles.shift.back() = r.shift[l];
      }
    }
    for (std::size_t t = 0; t < p.mesh.tets.size(); ++t) {
      std::array<int32_t, 4> k = p.mesh.tets[t];
      for (int32_t& v : k) v = to_global[static_cast<std::size_t>(v)];
      out.tets.push_back(k);
      out.materials.push_back(p.mesh.materials[t]);
    }
    const auto first = static_cast<int32_t>(roles.caps.size());
    for (std::size_t c = p.inherited_caps; c < r.caps.size(); ++c) {
      VertexRoles::Cap cap = r.caps[c];
      for (auto* faces : {&cap.removed, &cap.exposed})
        for (auto& f : *faces)
          for (int32_t& v : f) v = to_global[static_cast<std::size_t>(v)];
      roles.caps.push_back(cap);
    }
    for (const auto& [v, c] : r.cap_vertices)
      if (static_cast<std::size_t>(c) >= p.inherited_caps)
        roles.cap_vertices.push_back(
            {to_global[static_cast<std::size_t>(v)], first + c - static_cast<int32_t>(p.inherited_caps)});
  }
  std::sort(roles.cap_vertices.begin(), roles.cap_vertices.end());
  whole = std::move(out);
}

}  // namespace hewmesh::quality
