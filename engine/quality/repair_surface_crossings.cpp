#include <hewmesh/core/stopwatch.h>
#include <hewmesh/core/surface_intersections.h>
#include <hewmesh/core/tet_quality.h>
#include <hewmesh/quality/repair_surface_crossings.h>

#include <algorithm>
#include <array>

namespace hewmesh::quality {
namespace {

using Eigen::Vector3d;

// CSR of item → the indices of the records that hold it (vertex → tets, vertex → faces).
template <std::size_t N>
struct Incidence {
  std::vector<int32_t> offset, index;
  Incidence(std::size_t items, const std::vector<std::array<int32_t, N>>& records) : offset(items + 1, 0) {
    for (const auto& r : records)
      for (int32_t v : r) ++offset[static_cast<std::size_t>(v) + 1];
    for (std::size_t i = 0; i < items; ++i) offset[i + 1] += offset[i];
    index.resize(static_cast<std::size_t>(offset.back()));
    std::vector<int32_t> fill(offset.begin(), offset.end() - 1);
    for (std::size_t k = 0; k < records.size(); ++k)
      for (int32_t v : records[k]) index[static_cast<std::size_t>(fill[static_cast<std::size_t>(v)]++)] = static_cast<int32_t>(k);
  }
  template <class F>
  void each(std::size_t item, F&& f) const {
    for (int32_t k = offset[item]; k < offset[item + 1]; ++k) f(static_cast<std::size_t>(index[static_cast<std::size_t>(k)]));
  }
};

bool positive(const TetMesh& m, std::size_t t) {
  const auto& k = m.tets[t];
  return core::signed_volume(m.vertices[static_cast<std::size_t>(k[0])], m.vertices[static_cast<std::size_t>(k[1])],
                             m.vertices[static_cast<std::size_t>(k[2])], m.vertices[static_cast<std::size_t>(k[3])]) > 0;
}

// The state of one repair: the mesh, the reference, the incidences and each vertex's halvings so far.
struct Repair {
  TetMesh& m;
  const std::vector<Vector3d>& ref;
  const RepairSurfaceCrossingsParams& p;
  RepairSurfaceCrossingsReport& r;
  std::vector<uint8_t> halvings;
  Incidence<4> vt{0, {}};  // built on the first move only (the usual call finds nothing to move)

  bool away(std::size_t v) const { return v < ref.size() && m.vertices[v] != ref[v]; }
  Vector3d reference_of(int32_t v) const {
    const auto u = static_cast<std::size_t>(v);
    return u < ref.size() ? ref[u] : m.vertices[u];
  }
  bool crossed_at_reference(const std::vector<std::array<int32_t, 3>>& faces, const core::SurfaceFacePair& pr) const {
    const auto& a = faces[static_cast<std::size_t>(pr.a)];
    const auto& b = faces[static_cast<std::size_t>(pr.b)];
    return core::triangles_intersect({reference_of(a[0]), reference_of(a[1]), reference_of(a[2])}, a,
                                     {reference_of(b[0]), reference_of(b[1]), reference_of(b[2])}, b);
  }

  bool cross(const std::array<int32_t, 3>& a, const std::array<int32_t, 3>& b) const {
    const auto x = [&](int32_t v) { return m.vertices[static_cast<std::size_t>(v)]; };
    return core::triangles_intersect({x(a[0]), x(a[1]), x(a[2])}, a, {x(b[0]), x(b[1]), x(b[2])}, b);
  }

  // The worst Joe–Liu round v (<= 0: a tet inverted).
  double worst_round(std::size_t v) const {
    double q = 1;
    vt.each(v, [&](std::size_t t) {
      const auto& k = m.tets[t];
      q = std::min(q, core::joe_liu(m.vertices[static_cast<std::size_t>(k[0])], m.vertices[static_cast<std::size_t>(k[1])],
                                    m.vertices[static_cast<std::size_t>(k[2])], m.vertices[static_cast<std::size_t>(k[3])]));
    });
    return q;
  }

  // Parts faces a and b by the least harm: of the moves of one of their vertices a fraction of the way
  // back to its reference (the smallest fraction that parts them, per vertex), the one that leaves the
  // best worst Joe–Liu round the vertex, if any parts them with every tet positive. Returns the vertex moved, or −1.
  int32_t part(const std::array<int32_t, 3>& a, const std::array<int32_t, 3>& b) {
    if (vt.offset.size() != m.vertices.size() + 1) vt = Incidence<4>(m.vertices.size(), m.tets);
    static constexpr std::array<double, 6> kFractions{0.125, 0.25, 0.5, 0.75, 0.875, 1.0};
    int32_t best = -1;
    double best_q = 0;
    Vector3d best_x;
    for (const auto& f : {a, b})
      for (int32_t v : f) {
        const auto u = static_cast<std::size_t>(v);
        if (!away(u)) continue;
        const Vector3d old = m.vertices[u];
        for (double s : kFractions) {
          m.vertices[u] = s == 1.0 ? ref[u] : Vector3d(old + s * (ref[u] - old));
          if (cross(a, b)) continue;
          const double q = worst_round(u);
          if (q > best_q) best = v, best_q = q, best_x = m.vertices[u];
          break;
        }
        m.vertices[u] = old;
      }
    if (best >= 0) m.vertices[static_cast<std::size_t>(best)] = best_x, ++r.parted;
    return best;
  }

  // Moves v one step back towards its reference if no tet round it inverts; else asks (into `next`) the
  // other vertices of the tets that would invert to move back first.
  bool step(std::size_t v, std::vector<int32_t>& next) {
    if (vt.offset.size() != m.vertices.size() + 1) vt = Incidence<4>(m.vertices.size(), m.tets);
    const Vector3d old = m.vertices[v];
    const bool halve = halvings[v] < p.halvings;
    m.vertices[v] = halve ? Vector3d(ref[v] + 0.5 * (old - ref[v])) : ref[v];
    bool ok = true;
    vt.each(v, [&](std::size_t t) {
      if (positive(m, t)) return;
      ok = false;
      for (int32_t u : m.tets[t])
        if (static_cast<std::size_t>(u) != v && away(static_cast<std::size_t>(u))) next.push_back(u);
    });
    if (!ok) {
      m.vertices[v] = old;
      ++r.blocked;
      return false;
    }
    if (halve) ++halvings[v], ++r.halved;
    else ++r.reverted;
    return true;
  }
};

}  // namespace

RepairSurfaceCrossingsReport repair_surface_crossings(TetMesh& mesh, const std::vector<Vector3d>& reference,
                                                      const RepairSurfaceCrossingsParams& params,
                                                      const std::vector<uint8_t>* moved) {
  const core::Stopwatch t0;
  RepairSurfaceCrossingsReport r;
  const std::vector<std::array<int32_t, 3>> faces = core::tet_surface_faces(mesh);
  const std::size_t nv = mesh.vertices.size();
  Repair rep{mesh, reference, params, r, std::vector<uint8_t>(nv, 0)};
  // First round: the faces with a vertex that moved (or was appended), which are the only ones that can
  // cross now when the reference was embedded.
  std::vector<uint8_t> active(faces.size(), 0);
  for (std::size_t f = 0; f < faces.size(); ++f)
    for (int32_t v : faces[f]) {
      const auto u = static_cast<std::size_t>(v);
      if (moved ? (*moved)[u] != 0 : (u >= reference.size() || rep.away(u))) active[f] = 1;
    }
  r.tested_faces = std::count(active.begin(), active.end(), uint8_t{1});
  Incidence<3> vf{0, {}};  // built on the first move only
  std::vector<int32_t> asked;  // vertices asked to move back by a blocked move of the last round
  for (int round = 0;; ++round) {
    core::SurfaceIntersectionReport found = core::find_surface_intersections(mesh.vertices, faces, &active);
    // Pairs that cross at the reference positions too were not made by the moves: moving back cannot
    // part them, so they are left as they are.
    const auto before = found.pairs.size();
    std::erase_if(found.pairs, [&](const core::SurfaceFacePair& pr) { return rep.crossed_at_reference(faces, pr); });
    if (round == 0) r.found = static_cast<int64_t>(found.pairs.size()), r.inherited = static_cast<int64_t>(before - found.pairs.size());
    r.left = static_cast<int64_t>(found.pairs.size());
    if (found.pairs.empty() || round >= params.max_rounds) break;
    // Each pair still crossing is parted by the least harmful single move if one does it; the vertices of
    // the others all step back (halved, then undone).
    std::vector<int32_t> todo, next;
    std::vector<std::size_t> changed;
    for (const auto& pr : found.pairs) {
      const auto& a = faces[static_cast<std::size_t>(pr.a)];
      const auto& b = faces[static_cast<std::size_t>(pr.b)];
      if (!rep.cross(a, b)) continue;  // parted by an earlier move of this round
      const int32_t v = rep.part(a, b);
      if (v >= 0) {
        changed.push_back(static_cast<std::size_t>(v));
        continue;
      }
      for (int32_t f : {pr.a, pr.b})
        for (int32_t u : faces[static_cast<std::size_t>(f)]) todo.push_back(u);
    }
    todo.insert(todo.end(), asked.begin(), asked.end());
    std::sort(todo.begin(), todo.end());
    todo.erase(std::unique(todo.begin(), todo.end()), todo.end());
    for (int32_t v : todo) {
      const auto u = static_cast<std::size_t>(v);
      if (rep.away(u) && rep.step(u, next)) changed.push_back(u);
    }
    if (changed.empty() && next.empty()) break;  // every vertex of the crossing faces is at its reference
    // A round that only asked for help moves nothing; the helpers move in the next one.
    if (!changed.empty()) ++r.rounds;
    std::sort(next.begin(), next.end());
    next.erase(std::unique(next.begin(), next.end()), next.end());
    if (changed.empty() && next == asked) break;  // blocked for good
    asked = std::move(next);
    // The pairs found stay active (their faces may still cross), with the faces round every moved vertex.
    if (vf.offset.size() != nv + 1) vf = Incidence<3>(nv, faces);
    active.assign(faces.size(), 0);
    for (const auto& pr : found.pairs) active[static_cast<std::size_t>(pr.a)] = active[static_cast<std::size_t>(pr.b)] = 1;
    for (std::size_t u : changed) vf.each(u, [&](std::size_t f) { active[f] = 1; });
  }
  r.seconds = t0.seconds();
  return r;
}

}  // namespace hewmesh::quality
