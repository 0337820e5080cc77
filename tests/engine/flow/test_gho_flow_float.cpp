// The float CPU path of the GHO flow (gho_flow_float.h: the device kernels' arithmetic as C++) agrees with
// the double reference, keeps volumes, and does not depend on the thread count or the vertex order.
#include <catch2/catch.hpp>
#include <hewmesh/flow/gho_flow.h>
#include <hewmesh/flow/gho_flow_float.h>
#include <hewmesh/flow/label_surface.h>

#include <tbb/global_control.h>

#include <Eigen/Geometry>
#include <algorithm>

#include "flow_shapes.h"

using namespace hewmesh;

namespace {

double max_difference(const SurfaceMesh& a, const SurfaceMesh& b, double edge) {
  double d = 0;
  for (std::size_t i = 0; i < a.vertices.size(); ++i) d = std::max(d, (a.vertices[i] - b.vertices[i]).norm());
  return d / edge;
}

// A ball of radius 8 in a 24³ grid, label 2 for x >= 12 and 1 below: three interface patches and a fixed
// junction curve.
SurfaceMesh two_half_balls() {
  const test::Sphere ball{Eigen::Vector3d(11.3, 11.6, 11.45), 8.0};
  LabelVolume v = test::voxelise(24, [&](const Eigen::Vector3d& q) { return ball.inside(q); });
  for (int z = 0; z < 24; ++z)
    for (int y = 0; y < 24; ++y)
      for (int x = 12; x < 24; ++x)
        if (v.at(x, y, z)) v.at(x, y, z) = 2;
  return flow::label_surface(v);
}

}  // namespace

TEST_CASE("float CPU GHO flow matches the double reference within 1e-4 edge lengths after 20 steps", "[flow][float]") {
  const test::Boxes cube{{{Eigen::Vector3d(3.5, 3.5, 3.5), Eigen::Vector3d(19.5, 19.5, 19.5)}}};
  const test::Sphere ball{Eigen::Vector3d(11.3, 11.6, 11.45), 8.0};
  const SurfaceMesh shapes[3] = {
      flow::label_surface(test::voxelise(24, [&](const Eigen::Vector3d& p) { return cube.inside(p); })),
      flow::label_surface(test::voxelise(24, [&](const Eigen::Vector3d& p) { return ball.inside(p); })), two_half_balls()};
  for (const SurfaceMesh& shape : shapes) {
    for (flow::FlowKind k : {flow::FlowKind::Gho, flow::FlowKind::GhoIso}) {
      flow::GhoFlowParams p;
      p.flow = k;
      p.steps = 20;
      SurfaceMesh ref = shape, fl = shape;
      const double edge = flow::flow_frame(shape).scale;
      const flow::GhoFlowReport rr = flow::smooth_surface(ref, p);
      const flow::GhoFlowReport rf = flow::smooth_surface_float(fl, p);
      const double diff = max_difference(ref, fl, edge);
      INFO(to_string(k) << ", " << shape.vertices.size() << " vertices: max |x_float - x_ref| = " << diff
                        << " edge lengths; substeps " << rr.substeps << " / " << rf.substeps);
      CHECK(rf.device == "cpu-float");
      CHECK(rf.steps == 20);
      CHECK(std::abs(rf.substeps - rr.substeps) <= 1);
      CHECK(rr.rms_displacement > 0.01);
      CHECK(diff < 1e-4);
      CHECK(rf.max_relative_volume_change() < 1e-5);
      CHECK(rf.kernel_breakdown.count("flow_face_flux") == 1);
    }
  }
}

TEST_CASE("float CPU GHO flow gives the same surface on 1 and 2 threads and whatever the vertex order", "[flow][float]") {
  const SurfaceMesh shape = two_half_balls();
  const double edge = flow::flow_frame(shape).scale;
  flow::GhoFlowParams p;
  p.steps = 10;
  SurfaceMesh base = shape;
  const flow::GhoFlowReport r0 = flow::smooth_surface_float(base, p, 0);
  REQUIRE(r0.rms_displacement > 0.01);
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    SurfaceMesh serial = shape;
    flow::smooth_surface_float(serial, p, 0);
    CHECK(serial.vertices == base.vertices);  // every pass is per element: bit-identical
  }
  for (uint32_t chunk : {16u, 1024u}) {
    SurfaceMesh sorted = shape;
    const flow::GhoFlowReport r = flow::smooth_surface_float(sorted, p, chunk);
    INFO("chunk " << chunk);
    CHECK(r.substeps == r0.substeps);
    CHECK(max_difference(base, sorted, edge) < 1e-6);  // only the double volume sums' order differs
  }
}

TEST_CASE("float CPU GHO flow: laplace runs the reference, bad parameters are refused", "[flow][float]") {
  const SurfaceMesh shape = two_half_balls();
  flow::GhoFlowParams p;
  p.flow = flow::FlowKind::Laplace;
  p.steps = 3;
  SurfaceMesh a = shape, b = shape;
  flow::smooth_surface(a, p);
  const flow::GhoFlowReport r = flow::smooth_surface_float(b, p);
  CHECK(a.vertices == b.vertices);
  CHECK(r.device != "cpu-float");
  flow::GhoFlowParams bad;
  bad.dt = 0;
  SurfaceMesh c = shape;
  CHECK_THROWS(flow::smooth_surface_float(c, bad));
}

TEST_CASE("with the feature step, the float CPU GHO flow still matches the double reference on a turned solid", "[flow][float][features]") {
  // A box turned off the grid: its cuberille surface has sharp edges, bevels and pinches.
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  const Eigen::Vector3d c(14.1, 13.9, 14.2);
  const SurfaceMesh shape = flow::label_surface(test::voxelise(28, [&](const Eigen::Vector3d& q) {
    return test::box_sdf(R.transpose() * (q - c), Eigen::Vector3d::Constant(-7.3), Eigen::Vector3d::Constant(7.3)) < 0;
  }));
  flow::GhoFlowParams p;
  p.steps = 100;
  p.features.enabled = true;
  SurfaceMesh ref = shape, fl = shape;
  const double edge = flow::flow_frame(shape).scale;
  const flow::GhoFlowReport rr = flow::smooth_surface(ref, p);
  const flow::GhoFlowReport rf = flow::smooth_surface_float(fl, p);
  const double diff = max_difference(ref, fl, edge);
  INFO("max |x_float - x_ref| = " << diff << " edge lengths; edge vertices " << rr.features.edge_vertices << " / "
                                  << rf.features.edge_vertices);
  CHECK(rr.features.edge_vertices > 0);
  CHECK(rf.features.edge_vertices == rr.features.edge_vertices);
  CHECK(diff < 1e-4);
  CHECK(rf.max_relative_volume_change() < 1e-5);
}
