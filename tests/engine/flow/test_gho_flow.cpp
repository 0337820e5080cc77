// The GHO interface flow (engine/flow): volume kept, staircase removed, features kept, on voxelised
// solids whose true shape is known.
#include <catch2/catch.hpp>
#include <hewmesh/error.h>
#include <hewmesh/flow/anisotropy_weight.h>
#include <hewmesh/flow/gho_flow.h>
#include <hewmesh/flow/gho_kernels.h>
#include <hewmesh/flow/label_surface.h>
#include <hewmesh/flow/sharpen_features.h>
#include <hewmesh/flow/surface_topology.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "flow_shapes.h"

using namespace hewmesh;
using namespace hewmesh::test;

namespace {

SurfaceMesh sphere_surface(const Sphere& s) {
  return flow::label_surface(voxelise(48, [&](const Eigen::Vector3d& p) { return s.inside(p); }));
}
Boxes cube_solid() { return {{{Eigen::Vector3d(3.5, 3.5, 3.5), Eigen::Vector3d(19.5, 19.5, 19.5)}}}; }
Boxes ell_solid() {
  return {{{Eigen::Vector3d(3.5, 3.5, 3.5), Eigen::Vector3d(19.5, 11.5, 19.5)},
           {Eigen::Vector3d(3.5, 3.5, 3.5), Eigen::Vector3d(11.5, 19.5, 19.5)}}};
}
SurfaceMesh solid_surface(const Boxes& b) {
  return flow::label_surface(voxelise(24, [&](const Eigen::Vector3d& p) { return b.inside(p); }));
}
flow::GhoFlowParams flow_params(flow::FlowKind k, int steps) {
  flow::GhoFlowParams p;
  p.flow = k;
  p.steps = steps;
  return p;
}

}  // namespace

TEST_CASE("cuberille surface of a voxel sphere is closed, every vertex regular, and encloses its voxel count", "[flow]") {
  const Sphere s;
  const LabelVolume v = voxelise(48, [&](const Eigen::Vector3d& p) { return s.inside(p); });
  std::size_t voxels = 0;
  for (uint16_t l : v.data) voxels += l == 1;
  const SurfaceMesh m = flow::label_surface(v);
  const flow::SurfaceTopology t = flow::build_surface_topology(m);
  CHECK(t.free_count() == m.vertices.size());
  REQUIRE(t.patch_pairs.size() == 1);
  CHECK(t.patch_pairs[0] == std::array<uint16_t, 2>{1, 0});
  CHECK(material_volumes(m).at(1) == Approx(double(voxels)).epsilon(1e-12));
  // Euler characteristic of a sphere: V − E + F = 2 with E = 3F/2.
  CHECK(int64_t(m.vertices.size()) - int64_t(m.triangles.size()) / 2 == 2);
}

TEST_CASE("mean curvature of the GHO vertex pass is 1/R on a smooth sphere", "[flow]") {
  // Project the cuberille sphere onto the true sphere: a closed, irregular but smooth triangulation.
  const Sphere s;
  SurfaceMesh m = sphere_surface(s);
  for (auto& x : m.vertices) x = s.centre + s.radius * (x - s.centre).normalized();
  const flow::SurfaceTopology t = flow::build_surface_topology(m);
  const auto geo = flow::gho_vertex_pass(m.vertices, m, t);
  double mean = 0, area = 0;
  for (const auto& g : geo) mean += g.H * g.mass, area += g.mass;
  CHECK(mean / area == Approx(1.0 / s.radius).epsilon(0.02));
  CHECK(area == Approx(4 * M_PI * s.radius * s.radius).epsilon(0.01));
}

TEST_CASE("chi follows the five cases of eq. (11)", "[flow]") {
  int c = 0;
  CHECK(flow::anisotropy_weight(0.005, -0.002, 0.0015, -1e-5, 0.01, &c) == 1.0);
  CHECK(c == 1);
  CHECK(flow::anisotropy_weight(0.5, 0.3, 0.4, 0.15, 0.01, &c) == 0.0);
  CHECK(c == 2);
  CHECK(flow::anisotropy_weight(0.02, -0.5, -0.24, -0.01, 0.01, &c) == Approx(0.02 / 0.52));
  CHECK(c == 3);
  CHECK(flow::anisotropy_weight(0.5, 0.0, 0.25, 0.0, 0.01, &c) == 0.0);  // a crease: no smoothing across it
  CHECK(c == 4);
  CHECK(flow::anisotropy_weight(0.3, -0.28, 0.01, -0.084, 0.01, &c) == Approx(0.01 / 0.58));
  CHECK(c == 5);
}

TEST_CASE("sphere volume is kept within 0.5% and its RMS distance to the true sphere drops 3x after 100 GHO steps, while the umbrella Laplacian shrinks it", "[flow]") {
  const Sphere s;
  SurfaceMesh m = sphere_surface(s), lap = m;
  const double rms0 = s.rms_distance(m.vertices);
  const flow::GhoFlowReport r = flow::smooth_surface(m, flow_params(flow::FlowKind::Gho, 100));
  const double rms = s.rms_distance(m.vertices);
  const flow::GhoFlowReport rl = flow::smooth_surface(lap, flow_params(flow::FlowKind::Laplace, 100));
  const double shrink_lap = 1 - rl.volume_after.at(1) / rl.volume_before.at(1);
  INFO("rms " << rms0 << " -> " << rms << ", volume change " << r.max_relative_volume_change() << ", substeps "
              << r.substeps << ", chi cases " << r.chi_cases[0] << "/" << r.chi_cases[1] << "/" << r.chi_cases[2] << "/"
              << r.chi_cases[3] << "/" << r.chi_cases[4] << "; laplace shrinks " << shrink_lap);
  CHECK(r.steps == 100);
  CHECK(r.max_relative_volume_change() < 0.005);
  CHECK(rms * 3 < rms0);
  CHECK(r.free_vertices == m.vertices.size());
  CHECK(shrink_lap > 0.05);
  CHECK(shrink_lap > 10 * r.max_relative_volume_change());
}

TEST_CASE("GHO flow is volume preserving by itself: the sphere drifts < 0.5% without the volume correction", "[flow]") {
  const Sphere s;
  SurfaceMesh m = sphere_surface(s);
  flow::GhoFlowParams p = flow_params(flow::FlowKind::GhoIso, 100);
  p.preserve_volume = false;
  const flow::GhoFlowReport r = flow::smooth_surface(m, p);
  INFO("volume change without correction " << r.max_relative_volume_change());
  CHECK(r.max_relative_volume_change() < 0.005);
  CHECK(r.max_relative_volume_change() > 0);  // it was not corrected
}

TEST_CASE("anisotropic GHO keeps a cube's edges and corners better than the isotropic flow", "[flow]") {
  const Boxes cube = cube_solid();
  SurfaceMesh aniso = solid_surface(cube), iso = aniso;
  const FeatureEdges edges = right_angle_edges(aniso);
  REQUIRE(edges.face_pairs.size() == 12 * 16);
  const flow::GhoFlowReport ra = flow::smooth_surface(aniso, flow_params(flow::FlowKind::Gho, 100));
  const flow::GhoFlowReport ri = flow::smooth_surface(iso, flow_params(flow::FlowKind::GhoIso, 150));
  const double ha = cube.hausdorff(aniso.vertices), hi = cube.hausdorff(iso.vertices);
  const double aa = mean_feature_angle(aniso, edges), ai = mean_feature_angle(iso, edges);
  INFO("Hausdorff gho " << ha << " iso " << hi << "; edge angle gho " << aa << " iso " << ai);
  CHECK(ha < 0.7 * hi);
  CHECK(aa > 75.0);
  CHECK(aa > ai + 15.0);
  CHECK(ra.max_relative_volume_change() < 0.005);
  CHECK(ri.max_relative_volume_change() < 0.005);
}

TEST_CASE("anisotropic GHO keeps an L-block's re-entrant edge better than the isotropic flow", "[flow]") {
  const Boxes ell = ell_solid();
  SurfaceMesh aniso = solid_surface(ell), iso = aniso;
  const FeatureEdges edges = right_angle_edges(aniso);
  // The re-entrant edge is the line x = y = 11.5: its feature edges away from the caps (z in [4.5, 18.5]).
  FeatureEdges reentrant;
  for (const auto& fp : edges.face_pairs) {
    bool on = true;
    for (std::size_t f : {fp.first, fp.second})
      for (int32_t v : aniso.triangles[f])
        on = on && std::abs(aniso.vertices[v].x() - 11.5) <= 1 && std::abs(aniso.vertices[v].y() - 11.5) <= 1 &&
             std::abs(aniso.vertices[v].z() - 11.5) <= 7;
    if (on) reentrant.face_pairs.push_back(fp);
  }
  REQUIRE(reentrant.face_pairs.size() == 14);
  flow::smooth_surface(aniso, flow_params(flow::FlowKind::Gho, 100));
  flow::smooth_surface(iso, flow_params(flow::FlowKind::GhoIso, 150));
  const double ha = ell.hausdorff(aniso.vertices), hi = ell.hausdorff(iso.vertices);
  const double aa = mean_feature_angle(aniso, reentrant), ai = mean_feature_angle(iso, reentrant);
  INFO("Hausdorff gho " << ha << " iso " << hi << "; re-entrant edge angle gho " << aa << " iso " << ai);
  CHECK(ha < 0.7 * hi);
  CHECK(aa > ai + 15.0);
}

TEST_CASE("two materials side by side: the junction curve stays fixed and both volumes are kept within 0.5%", "[flow]") {
  // Two half-balls of labels 2 and 1 touching on the plane x = 23.5: interfaces {1,0}, {2,0}, {2,1}.
  const Sphere s;
  LabelVolume v = voxelise(48, [&](const Eigen::Vector3d& p) { return s.inside(p); });
  for (int z = 0; z < 48; ++z)
    for (int y = 0; y < 48; ++y)
      for (int x = 24; x < 48; ++x)
        if (v.at(x, y, z)) v.at(x, y, z) = 2;
  SurfaceMesh m = flow::label_surface(v);
  const SurfaceMesh before = m;
  const flow::SurfaceTopology t = flow::build_surface_topology(m);
  CHECK(t.patch_pairs.size() == 3);
  const flow::GhoFlowReport r = flow::smooth_surface(m, flow_params(flow::FlowKind::Gho, 40));
  std::size_t fixed_moved = 0;
  for (std::size_t i = 0; i < m.vertices.size(); ++i)
    if (!t.free[i] && (m.vertices[i] - before.vertices[i]).norm() > 0) ++fixed_moved;
  CHECK(fixed_moved == 0);
  CHECK(r.fixed_vertices > 0);
  REQUIRE(r.volume_after.size() == 2);
  CHECK(r.max_relative_volume_change() < 0.005);
  CHECK(r.rms_displacement > 0.05);
}

TEST_CASE("flow none moves nothing and reports unchanged volumes", "[flow]") {
  SurfaceMesh m = solid_surface(cube_solid());
  const SurfaceMesh before = m;
  const flow::GhoFlowReport r = flow::smooth_surface(m, flow_params(flow::FlowKind::None, 100));
  CHECK(r.max_displacement == 0);
  CHECK(r.max_relative_volume_change() == 0);
  CHECK(m.vertices == before.vertices);
}

TEST_CASE("flow names parse, and an unknown one is a clear InvalidInput error", "[flow]") {
  CHECK(flow::parse_flow_kind("gho-iso") == flow::FlowKind::GhoIso);
  CHECK(std::string(to_string(flow::parse_flow_kind("laplace"))) == "laplace");
  try {
    flow::parse_flow_kind("taubin");
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.kind() == ErrorKind::InvalidInput);
    CHECK(std::string(e.what()).find("taubin") != std::string::npos);
  }
}

namespace {

// A cube of half-size a turned off the grid (rotations about x, y, z in degrees) in an n³ grid.
struct TurnedCube {
  Eigen::Matrix3d R;
  Eigen::Vector3d centre;
  double a;
  TurnedCube(double half, Eigen::Vector3d deg, int n) : a(half) {
    const double d = M_PI / 180;
    R = (Eigen::AngleAxisd(deg.z() * d, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(deg.y() * d, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(deg.x() * d, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    centre = Eigen::Vector3d::Constant(0.5 * (n - 1) + 0.137);
  }
  Eigen::Vector3d local(const Eigen::Vector3d& p) const { return R.transpose() * (p - centre); }
  double sdf(const Eigen::Vector3d& p) const {
    return box_sdf(local(p), Eigen::Vector3d::Constant(-a), Eigen::Vector3d::Constant(a));
  }
  // Within 2 voxels of an edge: the two smallest of |a − |q_k|| are both below 2.
  bool near_edge(const Eigen::Vector3d& p) const {
    Eigen::Vector3d q = (a - local(p).cwiseAbs().array()).abs().matrix();
    std::sort(q.data(), q.data() + 3);
    return q(1) < 2.0;
  }
};

struct SurfaceErrors {
  double hausdorff = 0, face_rms = 0;
};

SurfaceErrors surface_errors(const TurnedCube& c, const SurfaceMesh& m) {
  SurfaceErrors e;
  double sq = 0;
  std::size_t n = 0;
  for (const auto& p : m.vertices) {
    const double d = std::abs(c.sdf(p));
    e.hausdorff = std::max(e.hausdorff, d);
    if (!c.near_edge(p)) sq += d * d, ++n;
  }
  e.face_rms = std::sqrt(sq / double(std::max<std::size_t>(n, 1)));
  return e;
}

}  // namespace

TEST_CASE("on a cube turned off the grid, gho with its feature step is >= 20% closer than gho-iso in Hausdorff, as good on faces, volumes within 0.5%", "[flow][features]") {
  const int n = 64;
  const TurnedCube cube(17.3, {23, 31, 11}, n);
  const SurfaceMesh input = flow::label_surface(voxelise(n, [&](const Eigen::Vector3d& p) { return cube.sdf(p) < 0; }));
  SurfaceMesh g = input, iso = input;
  flow::GhoFlowParams pg = flow_params(flow::FlowKind::Gho, 100);
  pg.features.enabled = true;
  const flow::GhoFlowReport rg = flow::smooth_surface(g, pg);
  const flow::GhoFlowReport ri = flow::smooth_surface(iso, flow_params(flow::FlowKind::GhoIso, 100));
  const SurfaceErrors e0 = surface_errors(cube, input), eg = surface_errors(cube, g), ei = surface_errors(cube, iso);
  INFO("Hausdorff input " << e0.hausdorff << " gho " << eg.hausdorff << " iso " << ei.hausdorff << "; face RMS input "
                          << e0.face_rms << " gho " << eg.face_rms << " iso " << ei.face_rms << "; features: "
                          << rg.features.edge_vertices << " edge, " << rg.features.corner_vertices << " corner, "
                          << rg.features.plane_vertices << " plane, " << rg.features.pinch_vertices << " pinch");
  CHECK(eg.hausdorff <= 0.8 * ei.hausdorff);
  CHECK(eg.face_rms <= ei.face_rms + 0.01);
  CHECK(eg.face_rms * 3 < e0.face_rms);
  CHECK(rg.features.edge_vertices > 0);
  CHECK(rg.max_relative_volume_change() < 0.005);
  CHECK(ri.max_relative_volume_change() < 0.005);
}

TEST_CASE("the feature step turns no triangle over and leaves a smooth sphere alone and when off changes nothing in gho", "[flow][features]") {
  const Sphere s;
  SurfaceMesh m = sphere_surface(s), plain = m;
  const double rms0 = s.rms_distance(m.vertices);
  flow::GhoFlowParams p = flow_params(flow::FlowKind::Gho, 100);
  p.features.enabled = true;
  const flow::GhoFlowReport r = flow::smooth_surface(m, p);
  flow::smooth_surface(plain, flow_params(flow::FlowKind::Gho, 100));
  CHECK(r.features.edge_vertices + r.features.corner_vertices == 0);
  CHECK(s.rms_distance(m.vertices) * 3 < rms0);
  CHECK(r.max_relative_volume_change() < 0.005);
  // Off by default: the same flow without the step is the plain flow, vertex for vertex.
  SurfaceMesh again = sphere_surface(s);
  flow::smooth_surface(again, flow_params(flow::FlowKind::Gho, 100));
  CHECK(again.vertices == plain.vertices);
  // On the turned cube, every triangle keeps its orientation.
  const int n = 40;
  const TurnedCube cube(9.3, {38, 13, 29}, n);
  SurfaceMesh c = flow::label_surface(voxelise(n, [&](const Eigen::Vector3d& q) { return cube.sdf(q) < 0; }));
  flow::smooth_surface(c, flow_params(flow::FlowKind::Gho, 100));
  const flow::SurfaceTopology t = flow::build_surface_topology(c);
  std::vector<Eigen::Vector3d> x = c.vertices;
  flow::FeatureParams fp;
  fp.enabled = true;
  const flow::FeatureReport fr = flow::sharpen_features(x, c, t, fp);
  CHECK(fr.edge_vertices > 0);
  std::size_t flipped = 0;
  for (const auto& tri : c.triangles) {
    const Eigen::Vector3d before = (c.vertices[tri[1]] - c.vertices[tri[0]]).cross(c.vertices[tri[2]] - c.vertices[tri[0]]);
    const Eigen::Vector3d after = (x[tri[1]] - x[tri[0]]).cross(x[tri[2]] - x[tri[0]]);
    flipped += after.dot(before) <= 0;
  }
  CHECK(flipped == 0);
}

TEST_CASE("on a small turned cube the feature step is >= 20% closer than gho-iso in Hausdorff with face RMS within 5% and volumes within 0.5%", "[flow][features]") {
  // Half-size 5 in 24³: a face is 10 voxels wide, so most of its vertices see an edge within the
  // plane fits' reach; planes fitted to a few samples along a strip must not tilt.
  const int n = 24;
  const TurnedCube cube(5.0, {23, 31, 11}, n);
  const SurfaceMesh input = flow::label_surface(voxelise(n, [&](const Eigen::Vector3d& p) { return cube.sdf(p) < 0; }));
  SurfaceMesh g = input, iso = input;
  flow::GhoFlowParams pg = flow_params(flow::FlowKind::Gho, 100);
  pg.features.enabled = true;
  const flow::GhoFlowReport rg = flow::smooth_surface(g, pg);
  const flow::GhoFlowReport ri = flow::smooth_surface(iso, flow_params(flow::FlowKind::GhoIso, 100));
  const SurfaceErrors eg = surface_errors(cube, g), ei = surface_errors(cube, iso);
  INFO("Hausdorff gho+features " << eg.hausdorff << " iso " << ei.hausdorff << "; face RMS " << eg.face_rms << " iso "
                                 << ei.face_rms << "; features: " << rg.features.edge_vertices << " edge, "
                                 << rg.features.plane_vertices << " plane");
  CHECK(eg.hausdorff <= 0.8 * ei.hausdorff);
  CHECK(eg.face_rms <= 1.05 * ei.face_rms);
  CHECK(rg.max_relative_volume_change() < 0.005);
}
