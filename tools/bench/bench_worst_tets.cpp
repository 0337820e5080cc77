// bench_worst_tets: where the worst tets of an (improved) tet mesh sit, to see which operation could fix them.
//   bench_worst_tets MESH.vtu [--worst N] [--min-dihedral D] [--max-dihedral D] [--joe-liu Q]
// For each of three orders (smallest minimum dihedral, largest maximum dihedral, smallest Joe–Liu) it takes
// the worst N tets (default 1000) and counts, over them:
//   roles    the vertex roles (vertex_roles.h, from this mesh's interfaces): i interior, s surface, c curve, k corner;
//   faces    how many of the tet's faces are interface or boundary faces;
//   edge     where the tet's extreme angle sits (for the dihedral orders; the worst of both for Joe–Liu): an edge
//            inside one material, an edge on one surface (two surface faces of one pair through it), a feature
//            edge (two pairs, or non-manifold);
//   tri      whether one of the tet's surface triangles is itself bad (largest angle > 150°: cap, smallest < 15°:
//            needle) — a bad surface triangle bounds the tet's dihedrals whatever the operations inside do;
//   flat     for the extreme edge on a surface: the angle between the two surface triangles through it
//            (180° = coplanar; near 180° an interface edge flip would be free).
// and prints the counts plus the counts below the thresholds (defaults 20°, 150°, 0.3: the improver's targets).
#include <hewmesh/io/mesh_io.h>
#include <hewmesh/core/tet_connectivity.h>
#include <hewmesh/core/tet_quality.h>
#include <hewmesh/quality/vertex_roles.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

using namespace hewmesh;
using namespace hewmesh::quality;

namespace {

const Eigen::Vector3d& P(const core::TetConnectivity& c, int32_t v) { return c.vertices[static_cast<std::size_t>(v)]; }

// The surface faces through edge ab: (third vertex, material pair key) per face.
struct EdgeSurface {
  std::vector<std::pair<int32_t, int64_t>> faces;
};

EdgeSurface edge_surface(const core::TetConnectivity& c, int32_t a, int32_t b) {
  EdgeSurface s;
  for (int32_t t : c.edge_tets(a, b)) {
    const auto& k = c.tets[static_cast<std::size_t>(t)];
    for (int32_t u : k) {
      if (u == a || u == b) continue;
      const int32_t n = c.face_neighbour(t, {a, b, u});
      const int32_t mt = c.materials[static_cast<std::size_t>(t)];
      const int32_t mn = n < 0 ? core::kOutside : c.materials[static_cast<std::size_t>(n)];
      if (mn == mt) continue;
      if (n >= 0 && mn < mt) continue;  // count an interface face once, from its lower-material side
      const int64_t key = std::min(mt, mn) * 100000LL + std::max(mt, mn);
      s.faces.push_back({u, key});
    }
  }
  return s;
}

double triangle_max_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, double* min_angle) {
  const Eigen::Vector3d p[3] = {a, b, c};
  double mx = 0, mn = 180;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d u = p[(i + 1) % 3] - p[i], w = p[(i + 2) % 3] - p[i];
    const double ang = std::atan2(u.cross(w).norm(), u.dot(w)) * 180 / M_PI;
    mx = std::max(mx, ang);
    mn = std::min(mn, ang);
  }
  *min_angle = mn;
  return mx;
}

// Angle (degrees) between the triangles abu and abw across ab (180 = flat).
double hinge_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& u, const Eigen::Vector3d& w) {
  const Eigen::Vector3d e = (b - a).normalized();
  Eigen::Vector3d x = u - a, y = w - a;
  x -= x.dot(e) * e;
  y -= y.dot(e) * e;
  return std::atan2(x.cross(y).norm(), x.dot(y)) * 180 / M_PI;
}

void classify(const core::TetConnectivity& c, const VertexRoles& roles, const std::vector<std::pair<double, int32_t>>& order,
              int worst_edge_mode, std::size_t n, const char* title) {
  std::map<std::string, int> by_roles, by_faces, by_edge, by_tri, by_flat, by_jl;
  n = std::min(n, order.size());
  for (std::size_t i = 0; i < n; ++i) {
    const int32_t t = order[i].second;
    const auto& k = c.tets[static_cast<std::size_t>(t)];
    int rc[4] = {0, 0, 0, 0};
    for (int32_t v : k) rc[static_cast<int>(roles.role[static_cast<std::size_t>(v)])]++;
    char rs[16];
    std::snprintf(rs, sizeof rs, "i%ds%dc%dk%d", rc[0], rc[1], rc[2], rc[3]);
    by_roles[rs]++;
    int surface_faces = 0;
    bool bad_cap = false, bad_needle = false;
    for (const auto& lf : kTetFaces) {
      const std::array<int32_t, 3> f{k[static_cast<std::size_t>(lf[0])], k[static_cast<std::size_t>(lf[1])], k[static_cast<std::size_t>(lf[2])]};
      const int32_t u = c.face_neighbour(t, f);
      if (u >= 0 && c.materials[static_cast<std::size_t>(u)] == c.materials[static_cast<std::size_t>(t)]) continue;
      ++surface_faces;
      double mn = 0;
      const double mx = triangle_max_angle(P(c, f[0]), P(c, f[1]), P(c, f[2]), &mn);
      bad_cap = bad_cap || mx > 150;
      bad_needle = bad_needle || mn < 15;
    }
    by_faces[std::to_string(surface_faces) + " surface faces"]++;
    const double q = c.quality(t);
    by_jl[q < 0.3 ? "<0.3" : q < 0.35 ? "0.3-0.35" : q < 0.4 ? "0.35-0.4" : q < 0.5 ? "0.4-0.5" : ">=0.5"]++;
    by_tri[bad_cap ? (bad_needle ? "cap+needle" : "cap (>150)") : bad_needle ? "needle (<15)" : "none"]++;
    const auto a = core::dihedral_angles(P(c, k[0]), P(c, k[1]), P(c, k[2]), P(c, k[3]));
    int e = 0;
    for (int j = 1; j < 6; ++j) {
      const bool better = worst_edge_mode == 0 ? a[static_cast<std::size_t>(j)] < a[static_cast<std::size_t>(e)]
                          : worst_edge_mode == 1 ? a[static_cast<std::size_t>(j)] > a[static_cast<std::size_t>(e)]
                                                 : std::abs(a[static_cast<std::size_t>(j)] - 90) > std::abs(a[static_cast<std::size_t>(e)] - 90);
      if (better) e = j;
    }
    const int32_t ea = k[static_cast<std::size_t>(kTetEdges[static_cast<std::size_t>(e)][0])];
    const int32_t eb = k[static_cast<std::size_t>(kTetEdges[static_cast<std::size_t>(e)][1])];
    const EdgeSurface s = edge_surface(c, ea, eb);
    std::string where;
    if (s.faces.empty()) where = "inside";
    else if (s.faces.size() == 2 && s.faces[0].second == s.faces[1].second) {
      where = s.faces[0].second < 0 ? "boundary surface" : "interface surface";
      const double h = hinge_angle(P(c, ea), P(c, eb), P(c, s.faces[0].first), P(c, s.faces[1].first));
      by_flat[h > 170 ? ">170" : h > 150 ? "150-170" : h > 120 ? "120-150" : "<120"]++;
    } else
      where = "feature (" + std::to_string(s.faces.size()) + " faces)";
    where += std::string(" / ends ") + "isck"[static_cast<int>(roles.role[static_cast<std::size_t>(ea)])] +
             "isck"[static_cast<int>(roles.role[static_cast<std::size_t>(eb)])];
    by_edge[where]++;
  }
  std::printf("== %s: worst %zu (worst value %.4f, last %.4f)\n", title, n, order.empty() ? 0.0 : order[0].first,
              n ? order[n - 1].first : 0.0);
  auto show = [](const char* name, const std::map<std::string, int>& m) {
    std::vector<std::pair<int, std::string>> v;
    for (const auto& [k, x] : m) v.push_back({-x, k});
    std::sort(v.begin(), v.end());
    std::printf("  %s:", name);
    for (const auto& [x, k] : v) std::printf("  %s %d;", k.c_str(), -x);
    std::printf("\n");
  };
  show("Joe-Liu", by_jl);
  show("roles", by_roles);
  show("faces", by_faces);
  show("extreme edge", by_edge);
  show("surface hinge at that edge", by_flat);
  show("bad surface triangle", by_tri);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_worst_tets MESH.vtu [--worst N] [--min-dihedral D] [--max-dihedral D] [--joe-liu Q]\n");
    return 2;
  }
  std::size_t worst = 1000;
  double dmin = 20, dmax = 150, jl = 0.3;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--worst") worst = static_cast<std::size_t>(std::atol(argv[i + 1]));
    else if (a == "--min-dihedral") dmin = std::atof(argv[i + 1]);
    else if (a == "--max-dihedral") dmax = std::atof(argv[i + 1]);
    else if (a == "--joe-liu") jl = std::atof(argv[i + 1]);
    else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  const TetMesh m = io::read_tet_mesh(argv[1]);
  const core::TetConnectivity c(m);
  const VertexRoles roles = classify_vertices(c);
  std::vector<std::pair<double, int32_t>> by_min, by_max, by_jl;
  long below_min = 0, above_max = 0, below_jl = 0;
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    const auto& k = m.tets[t];
    const auto a = core::dihedral_angles(P(c, k[0]), P(c, k[1]), P(c, k[2]), P(c, k[3]));
    const double mn = *std::min_element(a.begin(), a.end()), mx = *std::max_element(a.begin(), a.end());
    const double q = c.quality(static_cast<int32_t>(t));
    by_min.push_back({mn, static_cast<int32_t>(t)});
    by_max.push_back({-mx, static_cast<int32_t>(t)});
    by_jl.push_back({q, static_cast<int32_t>(t)});
    below_min += mn < dmin;
    above_max += mx > dmax;
    below_jl += q < jl;
  }
  std::sort(by_min.begin(), by_min.end());
  std::sort(by_max.begin(), by_max.end());
  std::sort(by_jl.begin(), by_jl.end());
  std::printf("%s: %zu tets; min dihedral < %.0f: %ld, max dihedral > %.0f: %ld, Joe-Liu < %.2f: %ld\n", argv[1],
              m.tets.size(), dmin, below_min, dmax, above_max, jl, below_jl);
  std::printf("roles: %lld interior, %lld surface, %lld curve, %lld corner\n", static_cast<long long>(roles.counts[0]),
              static_cast<long long>(roles.counts[1]), static_cast<long long>(roles.counts[2]),
              static_cast<long long>(roles.counts[3]));
  classify(c, roles, by_min, 0, worst, "smallest minimum dihedral");
  for (auto& x : by_max) x.first = -x.first;
  classify(c, roles, by_max, 1, worst, "largest maximum dihedral");
  classify(c, roles, by_jl, 2, worst, "smallest Joe-Liu");
  return 0;
}
