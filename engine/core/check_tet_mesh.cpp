#include <hewmesh/core/check_tet_mesh.h>
#include <hewmesh/core/surface_intersections.h>
#include <hewmesh/core/tet_quality.h>

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>

namespace hewmesh::core {
namespace {

struct Checker {
  const TetMesh& m;
  const TetMeshCheckParams& p;
  TetMeshCheckReport& r;

  void issue(const char* kind, int material, const Eigen::Vector3d& at, std::string detail) {
    if (static_cast<int>(r.examples.size()) < p.max_examples)
      r.examples.push_back({kind, material, at, std::move(detail)});
  }
  const Eigen::Vector3d& x(int32_t v) const { return m.vertices[static_cast<std::size_t>(v)]; }
};

// body(checker, begin, end, extra) over [0, n) in fixed chunks, in parallel, each chunk with its own
// counts and examples, merged into c in chunk order: the report (examples included) is the serial one.
template <class Extra, class Body>
std::vector<Extra> chunked(Checker& c, std::size_t n, Body body) {
  constexpr std::size_t grain = 16384;
  const std::size_t chunks = (n + grain - 1) / grain;
  std::vector<TetMeshCheckReport> reps(chunks);
  std::vector<Extra> extra(chunks);
  tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t k) {
    Checker local{c.m, c.p, reps[k]};
    body(local, k * grain, std::min(n, (k + 1) * grain), extra[k]);
  });
  for (auto& r : reps) {
    for (auto [into, x] : {std::pair{&c.r.boundary_faces, r.boundary_faces}, {&c.r.interface_faces, r.interface_faces},
                           {&c.r.bad_tets, r.bad_tets}, {&c.r.non_positive_tets, r.non_positive_tets},
                           {&c.r.overshared_faces, r.overshared_faces}, {&c.r.misoriented_faces, r.misoriented_faces},
                           {&c.r.open_edges, r.open_edges}, {&c.r.non_manifold_edges, r.non_manifold_edges},
                           {&c.r.non_manifold_vertices, r.non_manifold_vertices}})
      *into += x;
    for (auto& e : r.examples)
      if (static_cast<int>(c.r.examples.size()) < c.p.max_examples) c.r.examples.push_back(std::move(e));
  }
  return extra;
}
struct None {};

// Compressed buckets: entries grouped by an integer key in [0, n), in input order within a bucket.
template <class Entry>
struct Buckets {
  std::vector<int64_t> start;
  std::vector<Entry> items;
  std::size_t size() const { return start.size() - 1; }
  Entry* begin(std::size_t k) { return items.data() + start[k]; }
  Entry* end(std::size_t k) { return items.data() + start[k + 1]; }
};

// Two passes over the producer: count per key, then fill.
template <class Entry, class Produce>
Buckets<Entry> bucket(std::size_t keys, Produce produce) {
  Buckets<Entry> b;
  b.start.assign(keys + 1, 0);
  produce([&](std::size_t k, const Entry&) { b.start[k + 1]++; });
  std::partial_sum(b.start.begin(), b.start.end(), b.start.begin());
  b.items.resize(static_cast<std::size_t>(b.start.back()));
  std::vector<int64_t> fill(b.start.begin(), b.start.end() - 1);
  produce([&](std::size_t k, const Entry& e) { b.items[static_cast<std::size_t>(fill[k]++)] = e; });
  return b;
}

// Sorted copy of a triple and whether sorting took an odd number of swaps.
std::tuple<std::array<int32_t, 3>, bool> sort3(std::array<int32_t, 3> t) {
  bool odd = false;
  if (t[0] > t[1]) std::swap(t[0], t[1]), odd = !odd;
  if (t[1] > t[2]) std::swap(t[1], t[2]), odd = !odd;
  if (t[0] > t[1]) std::swap(t[0], t[1]), odd = !odd;
  return {t, odd};
}

struct SurfaceFace {
  std::array<int32_t, 3> v;  // oriented out of the material
  uint16_t material;
};

bool check_tets(Checker& whole) {
  const auto nv = static_cast<int64_t>(whole.m.vertices.size());
  if (whole.m.materials.size() != whole.m.tets.size()) {
    whole.r.bad_tets++;
    whole.issue("bad_tet", -1, Eigen::Vector3d::Zero(), "material array size differs from tet count");
    return false;
  }
  const int64_t bad_before = whole.r.bad_tets;
  chunked<None>(whole, whole.m.tets.size(), [nv](Checker& c, std::size_t t0, std::size_t t1, None&) {
  for (std::size_t t = t0; t < t1; ++t) {
    const auto& tt = c.m.tets[t];
    bool bad = false;
    for (int i = 0; i < 4; ++i) {
      if (tt[i] < 0 || tt[i] >= nv) bad = true;
      for (int j = 0; j < i; ++j) bad = bad || tt[i] == tt[j];
    }
    if (bad) {
      c.r.bad_tets++;
      c.issue("bad_tet", c.m.materials[t], Eigen::Vector3d::Zero(), "tet " + std::to_string(t));
      continue;
    }
    const double vol = core::signed_volume(c.x(tt[0]), c.x(tt[1]), c.x(tt[2]), c.x(tt[3]));
    if (!(vol > 0)) {
      c.r.non_positive_tets++;
      c.issue("non_positive_tet", c.m.materials[t], (c.x(tt[0]) + c.x(tt[1]) + c.x(tt[2]) + c.x(tt[3])) / 4,
              "tet " + std::to_string(t) + " volume " + std::to_string(vol));
    }
  }
  });
  return whole.r.bad_tets == bad_before;
}

std::vector<SurfaceFace> check_faces(Checker& whole) {
  struct FaceEntry {
    int32_t b, cc;
    uint32_t tf;  // tet * 4 + local face
  };
  const auto& tets = whole.m.tets;
  auto faces = bucket<FaceEntry>(whole.m.vertices.size(), [&](auto&& put) {
    for (std::size_t t = 0; t < tets.size(); ++t)
      for (int f = 0; f < 4; ++f) {
        const auto& lf = kTetFaces[static_cast<std::size_t>(f)];
        auto [s, odd] = sort3({tets[t][lf[0]], tets[t][lf[1]], tets[t][lf[2]]});
        (void)odd;
        put(static_cast<std::size_t>(s[0]), FaceEntry{s[1], s[2], static_cast<uint32_t>(t * 4 + f)});
      }
  });
  auto oriented = [&](uint32_t tf) {
    const auto& tt = tets[tf / 4];
    const auto& lf = kTetFaces[tf % 4];
    return std::array<int32_t, 3>{tt[lf[0]], tt[lf[1]], tt[lf[2]]};
  };
  auto parts = chunked<std::vector<SurfaceFace>>(whole, faces.size(), [&](Checker& c, std::size_t a0, std::size_t a1,
                                                                       std::vector<SurfaceFace>& surface) {
  for (std::size_t a = a0; a < a1; ++a) {
    FaceEntry* b = faces.begin(a);
    FaceEntry* e = faces.end(a);
    std::sort(b, e, [](const FaceEntry& l, const FaceEntry& rr) { return std::tie(l.b, l.cc) < std::tie(rr.b, rr.cc); });
    for (FaceEntry* i = b; i != e;) {
      FaceEntry* j = i;
      while (j != e && j->b == i->b && j->cc == i->cc) ++j;
      const auto n = j - i;
      auto at = [&] { return Eigen::Vector3d((c.x(static_cast<int32_t>(a)) + c.x(i->b) + c.x(i->cc)) / 3); };
      auto ids = [&] { return std::to_string(a) + "," + std::to_string(i->b) + "," + std::to_string(i->cc); };
      if (n == 1) {
        c.r.boundary_faces++;
        surface.push_back({oriented(i->tf), c.m.materials[i->tf / 4]});
      } else if (n == 2) {
        const bool o0 = std::get<1>(sort3(oriented(i[0].tf)));
        const bool o1 = std::get<1>(sort3(oriented(i[1].tf)));
        if (o0 == o1) {
          c.r.misoriented_faces++;
          c.issue("misoriented_face", -1, at(), "face " + ids());
        }
        const uint16_t m0 = c.m.materials[i[0].tf / 4], m1 = c.m.materials[i[1].tf / 4];
        if (m0 != m1) {
          c.r.interface_faces++;
          surface.push_back({oriented(i[0].tf), m0});
          surface.push_back({oriented(i[1].tf), m1});
        }
      } else {
        c.r.overshared_faces++;
        c.issue("overshared_face", -1, at(), "face " + ids() + " used by " + std::to_string(n) + " tets");
      }
      i = j;
    }
  }
  });
  std::size_t total = 0;
  for (const auto& p : parts) total += p.size();
  std::vector<SurfaceFace> surface;
  surface.reserve(total);
  for (const auto& p : parts) surface.insert(surface.end(), p.begin(), p.end());
  return surface;
}

void check_surface_edges(Checker& whole, const std::vector<SurfaceFace>& surface) {
  struct HalfEdge {
    int32_t other;
    uint16_t material;
    int8_t dir;  // +1: min -> other, -1: other -> min
  };
  auto edges = bucket<HalfEdge>(whole.m.vertices.size(), [&](auto&& put) {
    for (const auto& f : surface)
      for (int k = 0; k < 3; ++k) {
        const int32_t u = f.v[static_cast<std::size_t>(k)], w = f.v[static_cast<std::size_t>((k + 1) % 3)];
        if (u < w) put(static_cast<std::size_t>(u), HalfEdge{w, f.material, 1});
        else put(static_cast<std::size_t>(w), HalfEdge{u, f.material, -1});
      }
  });
  chunked<None>(whole, edges.size(), [&](Checker& c, std::size_t a0, std::size_t a1, None&) {
  for (std::size_t a = a0; a < a1; ++a) {
    HalfEdge* b = edges.begin(a);
    HalfEdge* e = edges.end(a);
    std::sort(b, e, [](const HalfEdge& l, const HalfEdge& rr) {
      return std::tie(l.material, l.other) < std::tie(rr.material, rr.other);
    });
    for (HalfEdge* i = b; i != e;) {
      HalfEdge* j = i;
      int plus = 0, minus = 0;
      while (j != e && j->material == i->material && j->other == i->other) (j->dir > 0 ? plus : minus)++, ++j;
      if (plus != 1 || minus != 1) {
        const Eigen::Vector3d at = (c.x(static_cast<int32_t>(a)) + c.x(i->other)) / 2;
        const std::string ids = "edge " + std::to_string(a) + "-" + std::to_string(i->other);
        if (plus + minus == 1) {
          c.r.open_edges++;
          c.issue("open_edge", i->material, at, ids);
        } else {
          c.r.non_manifold_edges++;
          c.issue("non_manifold_edge", i->material, at,
                  ids + " with " + std::to_string(plus + minus) + " faces");
        }
      }
      i = j;
    }
  }
  });
}

// The faces of one material around a vertex must form one fan: the link edges (x -> y for each face
// (v, x, y)) form one connected cycle.
void check_surface_vertices(Checker& whole, const std::vector<SurfaceFace>& surface) {
  struct LinkEdge {
    uint16_t material;
    int32_t x, y;
  };
  auto links = bucket<LinkEdge>(whole.m.vertices.size(), [&](auto&& put) {
    for (const auto& f : surface)
      for (std::size_t k = 0; k < 3; ++k)
        put(static_cast<std::size_t>(f.v[k]), LinkEdge{f.material, f.v[(k + 1) % 3], f.v[(k + 2) % 3]});
  });
  chunked<None>(whole, links.size(), [&](Checker& c, std::size_t v0, std::size_t v1, None&) {
  std::vector<int32_t> ids, parent;
  auto find = [&](int32_t i) {
    while (parent[static_cast<std::size_t>(i)] != i) i = parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    return i;
  };
  for (std::size_t v = v0; v < v1; ++v) {
    LinkEdge* b = links.begin(v);
    LinkEdge* e = links.end(v);
    std::sort(b, e, [](const LinkEdge& l, const LinkEdge& rr) { return l.material < rr.material; });
    for (LinkEdge* i = b; i != e;) {
      LinkEdge* j = i;
      ids.clear();
      while (j != e && j->material == i->material) ids.push_back(j->x), ids.push_back(j->y), ++j;
      std::sort(ids.begin(), ids.end());
      ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
      parent.resize(ids.size());
      std::iota(parent.begin(), parent.end(), 0);
      auto local = [&](int32_t g) {
        return static_cast<int32_t>(std::lower_bound(ids.begin(), ids.end(), g) - ids.begin());
      };
      int64_t components = static_cast<int64_t>(ids.size());
      for (LinkEdge* k = i; k != j; ++k) {
        const int32_t ra = find(local(k->x)), rb = find(local(k->y));
        if (ra != rb) parent[static_cast<std::size_t>(ra)] = rb, --components;
      }
      if (components > 1) {
        c.r.non_manifold_vertices++;
        c.issue("non_manifold_vertex", i->material, c.x(static_cast<int32_t>(v)),
                "vertex " + std::to_string(v) + " with " + std::to_string(components) + " fans");
      }
      i = j;
    }
  }
  });
}

void check_vertices(Checker& c) {
  std::vector<bool> used(c.m.vertices.size(), false);
  for (const auto& t : c.m.tets)
    for (int32_t v : t) used[static_cast<std::size_t>(v)] = true;
  for (std::size_t v = 0; v < used.size(); ++v)
    if (!used[v]) {
      c.r.unused_vertices++;
      c.issue("unused_vertex", -1, c.m.vertices[v], "vertex " + std::to_string(v));
    }
  const double tol = c.p.duplicate_tolerance > 0 ? c.p.duplicate_tolerance : 1e-12;
  std::vector<std::pair<std::array<int64_t, 3>, int32_t>> keys;
  keys.reserve(c.m.vertices.size());
  for (std::size_t v = 0; v < c.m.vertices.size(); ++v) {
    const auto& x = c.m.vertices[v];
    if (!x.allFinite()) {
      c.r.non_finite_vertices++;
      c.issue("non_finite_vertex", -1, Eigen::Vector3d::Zero(), "vertex " + std::to_string(v));
      continue;
    }
    keys.push_back({{std::llround(x[0] / tol), std::llround(x[1] / tol), std::llround(x[2] / tol)}, static_cast<int32_t>(v)});
  }
  tbb::parallel_sort(keys.begin(), keys.end());  // a total order (ties broken by index): as std::sort
  for (std::size_t k = 1; k < keys.size(); ++k)
    if (keys[k].first == keys[k - 1].first) {
      c.r.duplicate_vertices++;
      c.issue("duplicate_vertex", -1, c.m.vertices[static_cast<std::size_t>(keys[k].second)],
              "vertices " + std::to_string(keys[k - 1].second) + " and " + std::to_string(keys[k].second));
    }
}

}  // namespace

std::string TetMeshCheckReport::summary() const {
  std::string s;
  auto add = [&](int64_t n, const char* what) {
    if (n > 0) s += std::to_string(n) + " " + what + "\n";
  };
  add(bad_tets, "tets with bad vertex indices");
  add(non_positive_tets, "tets with non-positive volume");
  add(overshared_faces, "faces shared by more than two tets");
  add(misoriented_faces, "faces shared by two tets with the same orientation");
  add(open_edges, "open edges on a material's boundary surface");
  add(non_manifold_edges, "non-manifold edges on a material's boundary surface");
  add(non_manifold_vertices, "non-manifold vertices on a material's boundary surface");
  add(unused_vertices, "unused vertices");
  add(duplicate_vertices, "duplicate vertices");
  add(non_finite_vertices, "vertices with a non-finite coordinate");
  add(intersecting_faces, "pairs of surface faces that cross");
  return s;
}

TetMeshCheckReport check_tet_mesh(const TetMesh& mesh, const TetMeshCheckParams& params) {
  TetMeshCheckReport r;
  r.vertices = static_cast<int64_t>(mesh.vertices.size());
  r.tets = static_cast<int64_t>(mesh.tets.size());
  Checker c{mesh, params, r};
  if (!check_tets(c)) return r;  // indices must be valid for everything below
  r.materials = static_cast<int64_t>(mesh.material_list().size());
  const auto surface = check_faces(c);
  check_surface_edges(c, surface);
  check_surface_vertices(c, surface);
  check_vertices(c);
  if (params.surface_intersections && r.non_finite_vertices == 0) {
    const auto x = find_tet_surface_intersections(mesh);
    r.intersecting_faces = static_cast<int64_t>(x.search.count());
    for (const auto& pr : x.search.pairs)
      c.issue("surface_intersection", -1, pr.location,
              "surface faces " + std::to_string(pr.a) + " and " + std::to_string(pr.b) + " cross");
  }
  return r;
}

}  // namespace hewmesh::core
