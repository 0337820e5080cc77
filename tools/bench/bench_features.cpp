// bench_features: does the GHO flow keep the edges and corners of solids turned off the voxel grid?
//
// Voxelises prisms (a cube, an L-block: a polygon extruded along z) and cylinders, turned by several
// rotations and at several sizes, takes their cuberille surface (the staircase that a dual-contoured
// mesh's interface carries, flow/label_surface.h), runs `gho` and `gho-iso` and measures every vertex's
// distance to the true (analytic) surface: Hausdorff (largest) and RMS, split into vertices within
// `edge_radius` voxels of a true edge or corner and the others (faces), and the enclosed volume against
// the voxels' and the true one. Plus a voxelised sphere (RMS before and after).
//
//   bench_features [--quick] [--extra] [--steps N] [--size A]... [--rotation X/Y/Z]... [--solid NAME]
//                  [--no-sphere] [--cache DIR] [--write-labels DIR] [--svg FILE]
// Flows: gho, gho with the feature step (FeatureParams::enabled, sharpen_features.h: the gho row's flow,
// then the step), gho-iso. --quick: one size (half-size 17.3) and the three rotations; --extra: the
// sizes 12.6, 23.9 and rotations 17/53/4, 61/22/37 instead of the table's; --size, --rotation (each
// repeatable) and --solid (cube, cylinder or L-block) pick cases; --cache DIR keeps the flowed surfaces
// (keyed by solid, size, rotation and steps; stale once the flow changes) so that only the feature step
// is re-run; --write-labels writes the turned cube's labels (NIfTI) for `hewmesh mesh --flow` and the
// viewer's pictures; --svg draws the section of the cube (half-size 17.3, turned 23°/31°/11°) through its
// centre, across its z axis, after each flow. BENCH_FEATURES_VERBOSE=1 prints the step's counts and the
// five vertices that set gho+feat's Hausdorff distance (where they are, what the step did to them).
#include <hewmesh/flow/anisotropy_weight.h>
#include <hewmesh/flow/gho_flow.h>
#include <hewmesh/flow/label_surface.h>
#include <hewmesh/flow/surface_topology.h>
#include <hewmesh/flow/volume_correction.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/surface_mesh.h>
#include <hewmesh/volume.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

using namespace hewmesh;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

// A solid in its own frame: a 2D profile (polygon or circle) extruded over z ∈ [−h, h].
struct Solid {
  std::string name;
  std::vector<Vector2d> polygon;  // counter-clockwise; empty: a circle of radius `radius`
  double radius = 0, half_height = 0;

  double profile_sdf(const Vector2d& p) const {
    if (polygon.empty()) return p.norm() - radius;
    double d = 1e300;
    bool inside = false;
    for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
      const Vector2d a = polygon[j], b = polygon[i], e = b - a, w = p - a;
      const double t = std::clamp(w.dot(e) / e.squaredNorm(), 0.0, 1.0);
      d = std::min(d, (w - t * e).norm());
      if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < a.x() + (p.y() - a.y()) / (b.y() - a.y()) * e.x()) inside = !inside;
    }
    return inside ? -d : d;
  }
  double sdf(const Vector3d& q) const {
    const Vector2d w(profile_sdf(q.head<2>()), std::abs(q.z()) - half_height);
    return std::min(std::max(w.x(), w.y()), 0.0) + w.cwiseMax(0.0).norm();
  }
  // Distance to the solid's edges: the profile's corners extruded, and the profile's outline at z = ±h.
  double edge_distance(const Vector3d& q) const {
    const double dz = std::abs(q.z()) - half_height;
    const double outline = std::hypot(profile_sdf(q.head<2>()), dz);  // to the top/bottom rims
    double d = outline;
    for (const Vector2d& c : polygon)
      d = std::min(d, std::hypot((q.head<2>() - c).norm(), std::max(dz, 0.0)));
    return d;
  }
  double volume() const {
    double area = 0;
    if (polygon.empty()) area = std::numbers::pi * radius * radius;
    for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++)
      area += 0.5 * (polygon[j].x() * polygon[i].y() - polygon[i].x() * polygon[j].y());
    return area * 2 * half_height;
  }
};

Solid cube(double a) { return {"cube", {{-a, -a}, {a, -a}, {a, a}, {-a, a}}, 0, a}; }
Solid cylinder(double a) { return {"cylinder", {}, a, a}; }
Solid ell(double a) { return {"L-block", {{-a, -a}, {a, -a}, {a, 0}, {0, 0}, {0, a}, {-a, a}}, 0, 0.5 * a}; }

struct Placed {
  const Solid* solid;
  Eigen::Matrix3d R;  // world = centre + R · local
  Vector3d centre;
  Vector3d local(const Vector3d& p) const { return R.transpose() * (p - centre); }
};

Eigen::Matrix3d rotation(double ax, double ay, double az) {
  const double d = std::numbers::pi / 180;
  return (Eigen::AngleAxisd(az * d, Vector3d::UnitZ()) * Eigen::AngleAxisd(ay * d, Vector3d::UnitY()) *
          Eigen::AngleAxisd(ax * d, Vector3d::UnitX()))
      .toRotationMatrix();
}

LabelVolume voxelise(const Placed& s, int n) {
  LabelVolume v(Grid::axis_aligned({n, n, n}, {1, 1, 1}));
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
        if (s.solid->sdf(s.local(Vector3d(x, y, z))) < 0) v.at(x, y, z) = 1;
  return v;
}

struct Errors {
  double h_edge = 0, h_face = 0, rms_edge = 0, rms_face = 0, volume = 0, volume_true = 0;
  double h_fixed = 0;  // largest distance of a vertex the flow keeps fixed (a non-manifold pinch)
  std::size_t n_edge = 0, n_face = 0, n_fixed = 0;
  double hausdorff() const { return std::max(h_edge, h_face); }
};

Errors measure(const Placed& s, const SurfaceMesh& m, double edge_radius, double voxel_volume) {
  Errors e;
  double se = 0, sf = 0;
  const flow::SurfaceTopology topo = flow::build_surface_topology(m);
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const Vector3d q = s.local(m.vertices[i]);
    const double d = std::abs(s.solid->sdf(q));
    if (!topo.free[i]) e.h_fixed = std::max(e.h_fixed, d), ++e.n_fixed;
    if (s.solid->edge_distance(q) <= edge_radius) e.h_edge = std::max(e.h_edge, d), se += d * d, ++e.n_edge;
    else e.h_face = std::max(e.h_face, d), sf += d * d, ++e.n_face;
  }
  e.rms_edge = e.n_edge ? std::sqrt(se / double(e.n_edge)) : 0;
  e.rms_face = e.n_face ? std::sqrt(sf / double(e.n_face)) : 0;
  const double v = material_volumes(m).at(1);
  e.volume = v / voxel_volume - 1;
  e.volume_true = v / s.solid->volume() - 1;
  return e;
}

// The cut of a surface by the plane local z = 0, as segments in local (x, y).
std::vector<std::array<Vector2d, 2>> cut(const Placed& s, const SurfaceMesh& m) {
  std::vector<std::array<Vector2d, 2>> out;
  for (const auto& t : m.triangles) {
    Vector3d q[3];
    for (int k = 0; k < 3; ++k) q[k] = s.local(m.vertices[static_cast<std::size_t>(t[k])]);
    std::vector<Vector2d> hits;
    for (int k = 0; k < 3; ++k) {
      const Vector3d &a = q[k], &b = q[(k + 1) % 3];
      if ((a.z() < 0) != (b.z() < 0)) hits.push_back((a + (b - a) * (a.z() / (a.z() - b.z()))).head<2>());
    }
    if (hits.size() == 2) out.push_back({hits[0], hits[1]});
  }
  return out;
}

// An SVG of the cuts of several surfaces: the whole section, and a corner magnified 6x beside it.
void write_svg(const std::string& file, const Solid& solid, const std::vector<std::pair<std::string, std::vector<std::array<Vector2d, 2>>>>& cuts) {
  FILE* f = std::fopen(file.c_str(), "w");
  if (!f) return;
  const double a = solid.half_height, k = 10, pad = 3;
  const double w = 2 * (a + pad) * k;
  std::fprintf(f, "<svg xmlns='http://www.w3.org/2000/svg' width='%.0f' height='%.0f' font-family='sans-serif' font-size='13'>\n",
               2 * w + 20, w + 30);
  std::fprintf(f, "<rect width='100%%' height='100%%' fill='white'/>\n");
  const char* colours[] = {"#999999", "#1f77b4", "#2ca02c", "#d62728"};
  for (int panel = 0; panel < 2; ++panel) {
    // Panel 0: the section; panel 1: the corner (a, a), 6x.
    const double scale = panel == 0 ? k : 6 * k, ox = panel == 0 ? 0.0 : w + 20;
    const Vector2d centre = panel == 0 ? Vector2d(0, 0) : Vector2d(a - 1.5, a - 1.5);
    auto px = [&](const Vector2d& p) { return Vector2d(ox + w / 2 + (p.x() - centre.x()) * scale, 30 + w / 2 - (p.y() - centre.y()) * scale); };
    std::fprintf(f, "<svg x='%.0f' y='30' width='%.0f' height='%.0f' viewBox='%.0f 30 %.0f %.0f'>\n", ox, w, w, ox, w, w);
    const Vector2d c0 = px({-a, -a}), c1 = px({a, a});
    std::fprintf(f, "<rect x='%.2f' y='%.2f' width='%.2f' height='%.2f' fill='none' stroke='black' stroke-width='1'/>\n", c0.x(),
                 c1.y(), c1.x() - c0.x(), c0.y() - c1.y());
    for (std::size_t c = 0; c < cuts.size(); ++c)
      for (const auto& seg : cuts[c].second) {
        const Vector2d p = px(seg[0]), q = px(seg[1]);
        std::fprintf(f, "<line x1='%.2f' y1='%.2f' x2='%.2f' y2='%.2f' stroke='%s' stroke-width='%.1f'/>\n", p.x(), p.y(), q.x(), q.y(),
                     colours[c % 4], panel == 0 ? 1.0 : 2.0);
      }
    std::fprintf(f, "</svg>\n");
  }
  double x = 10;
  for (std::size_t c = 0; c < cuts.size(); ++c, x += 150)
    std::fprintf(f, "<text x='%.0f' y='18' fill='%s'>%s</text>\n", x, colours[c % 4], cuts[c].first.c_str());
  std::fprintf(f, "<text x='%.0f' y='18'>black: true cube</text>\n</svg>\n", x);
  std::fclose(f);
}

void print_row(const char* shape, double a, const char* rot, const char* flow, const Errors& e, double seconds) {
  std::printf("| %-8s | %4.1f | %-10s | %-7s | %6.3f | %6.3f | %6.3f | %6.3f | %6.3f | %+8.2e | %+8.2e | %zu, %.3f | %5.2f |\n",
              shape, a, rot, flow, e.hausdorff(), e.h_edge, e.rms_edge, e.h_face, e.rms_face, e.volume, e.volume_true,
              e.n_fixed, e.h_fixed, seconds);
}

// How χ classifies the input's vertices near the true edges and on the faces (cases 1..5 of eq. 11).
void print_chi_cases(const Placed& s, const SurfaceMesh& m, double edge_radius) {
  const flow::SurfaceTopology topo = flow::build_surface_topology(m);
  const std::vector<double> chi = flow::anisotropy_weights(m, topo, flow::AnisotropyParams{});
  std::size_t count[2][3] = {};  // [edge, face][chi < 0.1, 0.1..0.9, > 0.9]
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    if (!topo.free[i]) continue;
    const bool edge = s.solid->edge_distance(s.local(m.vertices[i])) <= edge_radius;
    ++count[edge ? 0 : 1][chi[i] < 0.1 ? 0 : (chi[i] > 0.9 ? 2 : 1)];
  }
  std::printf("|  |  |  | chi | edge vertices: %zu kept (chi < 0.1), %zu partly, %zu smoothed (> 0.9); face vertices: %zu, %zu, %zu |\n",
              count[0][0], count[0][1], count[0][2], count[1][0], count[1][1], count[1][2]);
}

double run_flow(SurfaceMesh& m, flow::FlowKind k, int steps) {
  flow::GhoFlowParams p;
  p.flow = k;
  p.steps = steps;
  const auto t0 = std::chrono::steady_clock::now();
  flow::smooth_surface(m, p);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The flowed positions of a case, read from (or written to) `dir` so that the feature step can be
// re-measured without re-running the flows; empty dir: no cache.
double cached_flow(SurfaceMesh& m, flow::FlowKind k, int steps, const std::string& dir, const std::string& key) {
  const std::filesystem::path file = dir.empty() ? std::filesystem::path() : std::filesystem::path(dir) / (key + "_" + flow::to_string(k) + ".bin");
  if (!dir.empty())
    if (FILE* f = std::fopen(file.c_str(), "rb")) {
      const std::size_t got = std::fread(m.vertices.data(), sizeof(Vector3d), m.vertices.size(), f);
      std::fclose(f);
      if (got == m.vertices.size()) return 0;
    }
  const double t = run_flow(m, k, steps);
  if (!dir.empty()) {
    std::filesystem::create_directories(dir);
    if (FILE* f = std::fopen(file.c_str(), "wb")) {
      std::fwrite(m.vertices.data(), sizeof(Vector3d), m.vertices.size(), f);
      std::fclose(f);
    }
  }
  return t;
}

// gho with the feature step: the same flow as `g` (deterministic), then the step (finish_features).
double add_features(SurfaceMesh& m, const SurfaceMesh& input, int steps, std::vector<uint8_t>& kinds) {
  flow::GhoFlowParams p;
  p.steps = steps;
  p.features.enabled = true;
  const auto t0 = std::chrono::steady_clock::now();
  const flow::SurfaceTopology topo = flow::build_surface_topology(input);
  flow::GhoFlowReport r;
  r.features = flow::sharpen_features(m.vertices, m, topo, p.features, &kinds);
  for (int k = 0; k < 2; ++k) flow::correct_volumes(m.vertices, m, topo, material_volumes(input));
  if (std::getenv("BENCH_FEATURES_VERBOSE"))
    std::printf("  features: %zu samples of %zu, %zu edge, %zu corner, %zu plane, %zu pinch, %zu demoted\n",
                r.features.face_samples, m.vertices.size(), r.features.edge_vertices, r.features.corner_vertices,
                r.features.plane_vertices, r.features.pinch_vertices, r.features.demoted);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The vertices that set gho+feat's Hausdorff distance: where they are (distance to a true edge or
// corner), what the flow and the feature step did to them.
void print_worst(const Placed& s, const SurfaceMesh& input, const SurfaceMesh& g, const SurfaceMesh& gf,
                 const std::vector<uint8_t>& kinds) {
  const flow::SurfaceTopology topo = flow::build_surface_topology(input);
  const std::vector<uint8_t> movable = flow::feature_movable(input, topo);
  std::vector<std::size_t> order(gf.vertices.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  auto err = [&](const SurfaceMesh& m, std::size_t i) { return s.solid->sdf(s.local(m.vertices[i])); };
  std::partial_sort(order.begin(), order.begin() + 5, order.end(),
                    [&](std::size_t a, std::size_t b) { return std::abs(err(gf, a)) > std::abs(err(gf, b)); });
  const char* kind_names[] = {"none", "plane", "edge", "corner"};
  for (int k = 0; k < 5; ++k) {
    const std::size_t i = order[static_cast<std::size_t>(k)];
    const Vector3d q = s.local(gf.vertices[i]);
    double corner = 1e300;
    for (const Vector2d& c : s.solid->polygon)
      for (double z : {-s.solid->half_height, s.solid->half_height}) corner = std::min(corner, (q - Vector3d(c.x(), c.y(), z)).norm());
    std::printf("  worst %d (vertex %zu): sdf %+.3f (gho %+.3f), to edge %.2f, to corner %.2f, %s, target %s, moved %.2f\n", k, i,
                err(gf, i), err(g, i), s.solid->edge_distance(q), s.solid->polygon.empty() ? 0.0 : corner,
                topo.free[i] ? "free" : (movable[i] ? "pinch" : "fixed"), kind_names[kinds.empty() ? 0 : kinds[i]],
                (gf.vertices[i] - g.vertices[i]).norm());
  }
}

struct Totals {
  double ratio_h = 0, ratio_face_rms = 0, ratio_h_feat = 0, ratio_face_rms_feat = 0, worst_h_feat = 0;
  double worst_face_rms_feat = 0;
  int count = 0, within = 0;  // within: gho+feat ≤ 0.8 × gho-iso's Hausdorff
  std::string ratios;         // per case, in the table's order
};

void bench_case(const Solid& solid, double a, const Vector3d& angles, int steps, double edge_radius, Totals& tot,
                const std::string& write_dir, const std::string& svg, const std::string& cache) {
  const int n = int(std::ceil(2 * a * std::sqrt(3.0))) + 8;
  const Placed s{&solid, rotation(angles.x(), angles.y(), angles.z()), Vector3d::Constant(0.5 * (n - 1) + 0.137)};
  const LabelVolume labels = voxelise(s, n);
  if (!write_dir.empty()) {
    std::filesystem::create_directories(write_dir);
    io::write_labels(labels, std::filesystem::path(write_dir) / (solid.name + "_" + std::to_string(int(a)) + ".nii.gz"));
  }
  const SurfaceMesh input = flow::label_surface(labels);
  const double voxels = material_volumes(input).at(1);
  char rot[64];
  std::snprintf(rot, sizeof rot, "%g/%g/%g", angles.x(), angles.y(), angles.z());
  print_row(solid.name.c_str(), a, rot, "input", measure(s, input, edge_radius, voxels), 0);
  print_chi_cases(s, input, edge_radius);
  SurfaceMesh g = input, iso = input;
  const std::string key = solid.name + "_" + std::to_string(a) + "_" + std::to_string(int(angles.x())) + "_" +
                          std::to_string(int(angles.y())) + "_" + std::to_string(int(angles.z())) + "_" + std::to_string(steps);
  const double tg = cached_flow(g, flow::FlowKind::Gho, steps, cache, key);
  const double ti = cached_flow(iso, flow::FlowKind::GhoIso, steps, cache, key);
  SurfaceMesh gf = g;
  std::vector<uint8_t> kinds;
  const double tf = tg + add_features(gf, input, steps, kinds);
  const Errors eg = measure(s, g, edge_radius, voxels), ei = measure(s, iso, edge_radius, voxels);
  const Errors ef = measure(s, gf, edge_radius, voxels);
  if (std::getenv("BENCH_FEATURES_VERBOSE")) print_worst(s, input, g, gf, kinds);
  if (!svg.empty())
    write_svg(svg, solid, {{"input (staircase)", cut(s, input)}, {"gho-iso", cut(s, iso)}, {"gho", cut(s, g)}, {"gho + features", cut(s, gf)}});
  print_row(solid.name.c_str(), a, rot, "gho", eg, tg);
  print_row(solid.name.c_str(), a, rot, "gho+feat", ef, tf);
  print_row(solid.name.c_str(), a, rot, "gho-iso", ei, ti);
  tot.ratio_h += eg.hausdorff() / ei.hausdorff();
  tot.ratio_face_rms += eg.rms_face / ei.rms_face;
  tot.ratio_h_feat += ef.hausdorff() / ei.hausdorff();
  tot.ratio_face_rms_feat += ef.rms_face / ei.rms_face;
  tot.worst_h_feat = std::max(tot.worst_h_feat, ef.hausdorff() / ei.hausdorff());
  tot.worst_face_rms_feat = std::max(tot.worst_face_rms_feat, ef.rms_face / ei.rms_face);
  tot.within += ef.hausdorff() <= 0.8 * ei.hausdorff();
  char buf[96];
  std::snprintf(buf, sizeof buf, "%s %.1f %s: %.2f (face RMS %+.0f%%)\n", solid.name.c_str(), a, rot, ef.hausdorff() / ei.hausdorff(),
                100 * (ef.rms_face / ei.rms_face - 1));
  tot.ratios += buf;
  ++tot.count;
  std::fflush(stdout);
}

void bench_sphere(int steps) {
  const double r = 20;
  const Vector3d c(23.6, 23.3, 23.45);
  LabelVolume v(Grid::axis_aligned({48, 48, 48}, {1, 1, 1}));
  for (int z = 0; z < 48; ++z)
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 48; ++x)
        if ((Vector3d(x, y, z) - c).norm() <= r) v.at(x, y, z) = 1;
  auto rms = [&](const SurfaceMesh& m) {
    double s = 0;
    for (const Vector3d& p : m.vertices) s += std::pow((p - c).norm() - r, 2);
    return std::sqrt(s / double(m.vertices.size()));
  };
  const SurfaceMesh input = flow::label_surface(v);
  const double v0 = material_volumes(input).at(1);
  for (int variant = 0; variant < 3; ++variant) {
    const flow::FlowKind k = variant == 2 ? flow::FlowKind::GhoIso : flow::FlowKind::Gho;
    SurfaceMesh m = input;
    double t = run_flow(m, k, steps);
    std::vector<uint8_t> kinds;
    if (variant == 1) t += add_features(m, input, steps, kinds);
    std::printf("| sphere r=20 | %-8s | %.3f | %.3f | %.2fx | %+8.2e | %5.2f |\n", variant == 1 ? "gho+feat" : flow::to_string(k), rms(input), rms(m),
                rms(input) / rms(m), material_volumes(m).at(1) / v0 - 1, t);
  }
}

}  // namespace

// A rotation "x/y/z" in degrees.
bool parse_rotation(const char* s, Vector3d& r) { return std::sscanf(s, "%lf/%lf/%lf", &r.x(), &r.y(), &r.z()) == 3; }

int main(int argc, char** argv) {
  bool quick = false, extra = false, sphere = true;
  int steps = 100;
  std::string write_dir, svg, cache, only;
  std::vector<double> sizes = {8.3, 17.3, 29.7};
  std::vector<Vector3d> rotations = {{23, 31, 11}, {7, 45, 60}, {38, 13, 29}};
  bool sizes_set = false, rotations_set = false;
  for (int i = 1; i < argc; ++i) {
    Vector3d r;
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--extra")) extra = true;
    else if (!std::strcmp(argv[i], "--no-sphere")) sphere = false;
    else if (!std::strcmp(argv[i], "--steps") && i + 1 < argc) steps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--write-labels") && i + 1 < argc) write_dir = argv[++i];
    else if (!std::strcmp(argv[i], "--svg") && i + 1 < argc) svg = argv[++i];
    else if (!std::strcmp(argv[i], "--cache") && i + 1 < argc) cache = argv[++i];
    else if (!std::strcmp(argv[i], "--solid") && i + 1 < argc) only = argv[++i];
    else if (!std::strcmp(argv[i], "--size") && i + 1 < argc) {
      if (!sizes_set) sizes.clear();
      sizes_set = true;
      sizes.push_back(std::atof(argv[++i]));
    } else if (!std::strcmp(argv[i], "--rotation") && i + 1 < argc && parse_rotation(argv[i + 1], r)) {
      if (!rotations_set) rotations.clear();
      rotations_set = true;
      rotations.push_back(r);
      ++i;
    } else {
      std::fprintf(stderr, "usage: bench_features [--quick] [--extra] [--steps N] [--size A]... [--rotation X/Y/Z]... "
                           "[--solid cube|cylinder|L-block] [--no-sphere] [--cache DIR] [--write-labels DIR] [--svg FILE]\n");
      return 2;
    }
  }
  if (quick) sizes = {17.3};
  // --extra: sizes and rotations outside the table above (not looked at while the feature step was made).
  if (extra) sizes = {12.6, 23.9}, rotations = {{17, 53, 4}, {61, 22, 37}};
  const double edge_radius = 2.0;
  std::printf("%d steps; edge vertices: within %.1f voxels of a true edge or corner; volume: against the voxels' "
              "and the true solid's\n\n",
              steps, edge_radius);
  std::printf("| solid | half-size | rotation | flow | Hausdorff | H edge | RMS edge | H face | RMS face | dV voxels | "
              "dV true | fixed: count, H | s |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  Totals tot;
  for (double a : sizes) {
    const Solid solids[] = {cube(a), cylinder(a), ell(a)};
    for (const Solid& solid : solids)
      for (const Vector3d& rot : rotations)
        if (only.empty() || only == solid.name)
          bench_case(solid, a, rot, steps, edge_radius, tot, rot == rotations[0] ? write_dir : std::string(),
                     solid.name == "cube" && a == 17.3 && rot == rotations[0] ? svg : std::string(), cache);
  }
  std::printf("\nmean gho/gho-iso: Hausdorff %.3f, face RMS %.3f; gho+features/gho-iso: Hausdorff %.3f (worst %.3f), "
              "face RMS %.3f (worst %.3f); %d of %d cases at <= 0.8\n\n%s\n",
              tot.ratio_h / tot.count, tot.ratio_face_rms / tot.count, tot.ratio_h_feat / tot.count, tot.worst_h_feat,
              tot.ratio_face_rms_feat / tot.count, tot.worst_face_rms_feat, tot.within, tot.count, tot.ratios.c_str());
  if (!sphere) return 0;
  std::printf("| sphere | flow | RMS before | RMS after | gain | dV voxels | s |\n|---|---|---|---|---|---|---|\n");
  bench_sphere(steps);
  return 0;
}
