#include <hewmesh/core/check_hex_mesh.h>
#include <hewmesh/core/hex_topology.h>
#include <hewmesh/core/hex_quality.h>
#include <hewmesh/core/surface_intersections.h>

#include "parallel.h"

#include <tbb/parallel_invoke.h>
#include <tbb/parallel_sort.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <tuple>

namespace hewmesh::core {
namespace {

struct Checker {
  const HexMesh& m;
  const HexMeshCheckParams& p;
  HexMeshCheckReport& r;

  void issue(const char* kind, int material, const Eigen::Vector3d& at, std::string detail) {
    if (static_cast<int>(r.examples.size()) < p.max_examples) r.examples.push_back({kind, material, at, std::move(detail)});
  }
  const Eigen::Vector3d& x(int32_t v) const { return m.vertices[static_cast<std::size_t>(v)]; }
};

bool check_indices(Checker& c) {
  const auto nv = static_cast<int64_t>(c.m.vertices.size());
  if (c.m.materials.size() != c.m.hexes.size()) {
    c.r.bad_hexes++;
    c.issue("bad_hex", -1, Eigen::Vector3d::Zero(), "material array size differs from hex count");
    return false;
  }
  for (std::size_t h = 0; h < c.m.hexes.size(); ++h) {
    const auto& hh = c.m.hexes[h];
    bool bad = false;
    for (int i = 0; i < 8; ++i) {
      if (hh[static_cast<std::size_t>(i)] < 0 || hh[static_cast<std::size_t>(i)] >= nv) bad = true;
      for (int j = 0; j < i; ++j) bad = bad || hh[static_cast<std::size_t>(i)] == hh[static_cast<std::size_t>(j)];
    }
    if (bad) {
      c.r.bad_hexes++;
      c.issue("bad_hex", c.m.materials[h], Eigen::Vector3d::Zero(), "hex " + std::to_string(h));
    }
  }
  return c.r.bad_hexes == 0;
}

// Corner Jacobians, in fixed chunks merged in hex order (the examples are the serial loop's).
void check_jacobians(Checker& c) {
  struct Part {
    int64_t count = 0;
    std::vector<HexMeshIssue> examples;
  };
  core::detail::for_fixed_chunks<Part>(
      c.m.hexes.size(), 32768,
      [&](std::size_t b, std::size_t e, Part& p) {
        for (std::size_t h = b; h < e; ++h) {
          const auto x = core::hex_points(c.m, h);
          for (int k = 0; k < 8; ++k)
            if (core::corner_jacobian(x, k).determinant() <= 0) {
              p.count++;
              if (static_cast<int>(p.examples.size()) < c.p.max_examples)
                p.examples.push_back({"non_positive_hex", c.m.materials[h], x[static_cast<std::size_t>(k)],
                                      "hex " + std::to_string(h) + " corner " + std::to_string(k)});
              break;
            }
        }
      },
      [&](Part& p) {
        c.r.non_positive_hexes += p.count;
        for (auto& e : p.examples)
          if (static_cast<int>(c.r.examples.size()) < c.p.max_examples) c.r.examples.push_back(std::move(e));
      });
}

// Two faces with the same vertex set are oppositely oriented when one's cyclic order reversed is the other's.
bool opposite(const std::array<int32_t, 4>& a, const std::array<int32_t, 4>& b) {
  for (int s = 0; s < 4; ++s) {
    bool same = true;
    for (int i = 0; i < 4 && same; ++i) same = a[static_cast<std::size_t>(i)] == b[static_cast<std::size_t>((s + 4 - i) % 4)];
    if (same) return true;
  }
  return false;
}

struct DirectedEdge {
  uint16_t material;
  int32_t lo, hi;
  bool forward;  // lo -> hi
  auto key() const { return std::tie(material, lo, hi); }
};

struct FanCorner {
  uint16_t material;
  int32_t v, prev, next;
};

void check_surfaces(Checker& c, const std::vector<int64_t>& nb) {
  std::vector<DirectedEdge> edges;
  std::vector<FanCorner> corners;
  for (std::size_t h = 0; h < c.m.hexes.size(); ++h)
    for (int f = 0; f < 6; ++f) {
      const int64_t face = static_cast<int64_t>(6 * h) + f, other = nb[static_cast<std::size_t>(face)];
      const auto q = hex_face(c.m, h, f);
      if (other == kOvershared) continue;
      if (other >= 0 && static_cast<std::size_t>(other) > static_cast<std::size_t>(face)) {
        const auto q2 = hex_face(c.m, static_cast<std::size_t>(other / 6), static_cast<int>(other % 6));
        if (!opposite(q, q2)) {
          c.r.misoriented_faces++;
          c.issue("misoriented_face", -1, c.x(q[0]), "hexes " + std::to_string(h) + ", " + std::to_string(other / 6));
        }
        if (c.m.materials[h] != c.m.materials[static_cast<std::size_t>(other / 6)]) c.r.interface_faces++;
      }
      if (other == kBoundaryFace) c.r.boundary_faces++;
      if (!is_material_boundary(c.m, nb, face)) continue;
      const uint16_t mat = c.m.materials[h];
      for (int i = 0; i < 4; ++i) {
        const int32_t a = q[static_cast<std::size_t>(i)], b = q[static_cast<std::size_t>((i + 1) % 4)];
        edges.push_back({mat, std::min(a, b), std::max(a, b), a < b});
        corners.push_back({mat, b, a, q[static_cast<std::size_t>((i + 2) % 4)]});
      }
    }
  tbb::parallel_sort(edges.begin(), edges.end(), [](const DirectedEdge& a, const DirectedEdge& b) {
    return std::tie(a.material, a.lo, a.hi, a.forward) < std::tie(b.material, b.lo, b.hi, b.forward);
  });
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    int fw = 0, bw = 0;
    for (; j < edges.size() && edges[j].key() == edges[i].key(); ++j) (edges[j].forward ? fw : bw)++;
    if (fw == 0 || bw == 0) {
      c.r.open_edges++;
      c.issue("open_edge", edges[i].material, c.x(edges[i].lo), "vertices " + std::to_string(edges[i].lo) + ", " + std::to_string(edges[i].hi));
    } else if (fw > 1 || bw > 1) {
      c.r.non_manifold_edges++;
      c.issue("non_manifold_edge", edges[i].material, c.x(edges[i].lo),
              "vertices " + std::to_string(edges[i].lo) + ", " + std::to_string(edges[i].hi));
    }
    i = j;
  }
  tbb::parallel_sort(corners.begin(), corners.end(), [](const FanCorner& a, const FanCorner& b) {
    return std::tie(a.material, a.v, a.prev, a.next) < std::tie(b.material, b.v, b.prev, b.next);
  });
  std::vector<uint8_t> seen;
  for (std::size_t i = 0; i < corners.size();) {
    std::size_t j = i;
    while (j < corners.size() && corners[j].material == corners[i].material && corners[j].v == corners[i].v) ++j;
    seen.assign(j - i, 0);
    int fans = 0;
    for (std::size_t s = 0; s < j - i; ++s) {
      if (seen[s]) continue;
      ++fans;
      // Follow the fan: the quad after corner k is the one entering v from k's next vertex.
      for (std::size_t k = s; k != SIZE_MAX && !seen[k];) {
        seen[k] = 1;
        std::size_t succ = SIZE_MAX;
        for (std::size_t t = 0; t < j - i; ++t)
          if (!seen[t] && corners[i + t].prev == corners[i + k].next) succ = t;
        k = succ;
      }
    }
    if (fans > 1) {
      c.r.non_manifold_vertices++;
      c.issue("non_manifold_vertex", corners[i].material, c.x(corners[i].v), "vertex " + std::to_string(corners[i].v));
    }
    i = j;
  }
}

void check_vertices(Checker& c) {
  std::vector<uint8_t> used(c.m.vertices.size(), 0);
  for (const auto& h : c.m.hexes)
    for (int32_t v : h) used[static_cast<std::size_t>(v)] = 1;
  for (std::size_t v = 0; v < used.size(); ++v)
    if (!used[v]) {
      c.r.unused_vertices++;
      c.issue("unused_vertex", -1, c.m.vertices[v], "vertex " + std::to_string(v));
    }
  std::vector<std::pair<std::array<int64_t, 3>, int32_t>> keyed;
  keyed.reserve(c.m.vertices.size());
  const double tol = std::max(c.p.duplicate_tolerance, 1e-300);
  for (std::size_t v = 0; v < c.m.vertices.size(); ++v) {
    const auto& x = c.m.vertices[v];
    if (!x.allFinite()) {
      c.r.non_finite_vertices++;
      c.issue("non_finite_vertex", -1, Eigen::Vector3d::Zero(), "vertex " + std::to_string(v));
      continue;
    }
    keyed.push_back({{std::llround(x[0] / tol), std::llround(x[1] / tol), std::llround(x[2] / tol)}, static_cast<int32_t>(v)});
  }
  tbb::parallel_sort(keyed.begin(), keyed.end());
  for (std::size_t i = 1; i < keyed.size(); ++i)
    if (keyed[i].first == keyed[i - 1].first) {
      c.r.duplicate_vertices++;
      c.issue("duplicate_vertex", -1, c.m.vertices[static_cast<std::size_t>(keyed[i].second)],
              "vertices " + std::to_string(keyed[i - 1].second) + ", " + std::to_string(keyed[i].second));
    }
}

// Crossing surface quads: each boundary quad and each interface quad once, as two triangles.
void check_intersections(Checker& c, const std::vector<int64_t>& nb) {
  std::vector<std::array<int32_t, 3>> triangles;
  for (std::size_t h = 0; h < c.m.hexes.size(); ++h)
    for (int f = 0; f < 6; ++f) {
      const int64_t face = static_cast<int64_t>(6 * h) + f, other = nb[static_cast<std::size_t>(face)];
      const bool boundary = other == kBoundaryFace;
      const bool interface = other >= 0 && other > face && is_material_boundary(c.m, nb, face);
      if (!boundary && !interface) continue;
      const auto q = hex_face(c.m, h, f);
      triangles.push_back({q[0], q[1], q[2]});
      triangles.push_back({q[0], q[2], q[3]});
    }
  const auto x = find_surface_intersections(c.m.vertices, triangles);
  for (const auto& pr : x.pairs) {
    if (pr.a / 2 == pr.b / 2) continue;  // the two halves of one quad
    c.r.intersecting_faces++;
    c.issue("surface_intersection", -1, pr.location, "surface triangles " + std::to_string(pr.a) + " and " + std::to_string(pr.b) + " cross");
  }
}

}  // namespace

std::string HexMeshCheckReport::summary() const {
  std::string s;
  auto line = [&](int64_t n, const char* what) {
    if (n) s += std::to_string(n) + " " + what + "\n";
  };
  line(bad_hexes, "hexes with bad vertex indices");
  line(non_positive_hexes, "hexes with a non-positive corner Jacobian");
  line(overshared_faces, "faces used by three or more hexes");
  line(misoriented_faces, "shared faces with the same orientation on both sides");
  line(open_edges, "open material-surface edges");
  line(non_manifold_edges, "non-manifold material-surface edges");
  line(non_manifold_vertices, "non-manifold material-surface vertices");
  line(unused_vertices, "unused vertices");
  line(duplicate_vertices, "duplicate vertices");
  line(non_finite_vertices, "vertices with a non-finite coordinate");
  line(intersecting_faces, "pairs of surface triangles that cross");
  return s;
}

HexMeshCheckReport check_hex_mesh(const HexMesh& mesh, const HexMeshCheckParams& params) {
  HexMeshCheckReport r;
  r.vertices = static_cast<int64_t>(mesh.vertices.size());
  r.hexes = static_cast<int64_t>(mesh.hexes.size());
  Checker c{mesh, params, r};
  if (!check_indices(c)) return r;
  r.materials = static_cast<int64_t>(mesh.material_list().size());
  // Three independent parts at once, each with its own report, merged in the serial order.
  HexMeshCheckReport rj, rs, rv;
  tbb::parallel_invoke(
      [&] {
        Checker cj{mesh, params, rj};
        check_jacobians(cj);
      },
      [&] {
        Checker cs{mesh, params, rs};
        const auto nb = hex_face_neighbours(mesh);
        for (int64_t n : nb) rs.overshared_faces += n == kOvershared;
        check_surfaces(cs, nb);
        rs.doublets = count_doublets(mesh, nb);
        const bool finite = std::all_of(mesh.vertices.begin(), mesh.vertices.end(), [](const Eigen::Vector3d& v) { return v.allFinite(); });
        if (params.surface_intersections && finite) check_intersections(cs, nb);
      },
      [&] {
        Checker cv{mesh, params, rv};
        check_vertices(cv);
      });
  for (const HexMeshCheckReport* p : {&rj, &rs, &rv}) {
    for (auto [into, x] : {std::pair{&r.boundary_faces, p->boundary_faces}, {&r.interface_faces, p->interface_faces},
                           {&r.doublets, p->doublets}, {&r.non_positive_hexes, p->non_positive_hexes},
                           {&r.overshared_faces, p->overshared_faces}, {&r.misoriented_faces, p->misoriented_faces},
                           {&r.open_edges, p->open_edges}, {&r.non_manifold_edges, p->non_manifold_edges},
                           {&r.non_manifold_vertices, p->non_manifold_vertices}, {&r.unused_vertices, p->unused_vertices},
                           {&r.duplicate_vertices, p->duplicate_vertices}, {&r.non_finite_vertices, p->non_finite_vertices},
                           {&r.intersecting_faces, p->intersecting_faces}})
      *into += x;
    for (const auto& e : p->examples)
      if (static_cast<int>(r.examples.size()) < params.max_examples) r.examples.push_back(e);
  }
  return r;
}

}  // namespace hewmesh::core
