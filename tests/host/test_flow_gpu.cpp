// The GHO flow kernels on the device agree with the engine's CPU reference (float vs double).
#include <catch2/catch.hpp>
#include <hewmesh/flow/gho_flow.h>
#include <hewmesh/flow/gho_flow_float.h>
#include <hewmesh/flow/label_surface.h>
#include <hewmesh/gpu/flow_gpu.h>

#include <Eigen/Geometry>
#include <algorithm>

#include "../engine/flow_shapes.h"
#include "gpu_test_context.h"

using namespace hewmesh;

namespace {

// Largest vertex distance between two runs, in units of the input's mean edge length.
double max_difference(const SurfaceMesh& a, const SurfaceMesh& b, double edge) {
  double d = 0;
  for (std::size_t i = 0; i < a.vertices.size(); ++i) d = std::max(d, (a.vertices[i] - b.vertices[i]).norm());
  return d / edge;
}

// A ball of radius 8 in a 24³ grid, label 2 for x >= 12 and 1 below: interfaces {1,0}, {2,0}, {2,1} and a
// fixed junction curve.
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

TEST_CASE("GPU GHO flow matches the CPU reference within 1e-4 edge lengths after 20 steps on a voxel cube and sphere", "[flow][gpu]") {
  HEWMESH_REQUIRE_GPU();
  const test::Boxes cube{{{Eigen::Vector3d(3.5, 3.5, 3.5), Eigen::Vector3d(19.5, 19.5, 19.5)}}};
  const test::Sphere ball{Eigen::Vector3d(11.3, 11.6, 11.45), 8.0};
  const SurfaceMesh shapes[2] = {
      flow::label_surface(test::voxelise(24, [&](const Eigen::Vector3d& p) { return cube.inside(p); })),
      flow::label_surface(test::voxelise(24, [&](const Eigen::Vector3d& p) { return ball.inside(p); }))};
  for (const SurfaceMesh& shape : shapes) {
    for (flow::FlowKind k : {flow::FlowKind::Gho, flow::FlowKind::GhoIso}) {
      flow::GhoFlowParams p;
      p.flow = k;
      p.steps = 20;
      SurfaceMesh cpu = shape, gpu = shape;
      const double edge = flow::flow_frame(shape).scale;
      const flow::GhoFlowReport rc = flow::smooth_surface(cpu, p);
      const flow::GhoFlowReport rg = gpu::smooth_surface_gpu(ctx, gpu, p);
      const double diff = max_difference(cpu, gpu, edge);
      INFO(to_string(k) << ": max |x_gpu - x_cpu| = " << diff << " edge lengths; rms displacement cpu "
                        << rc.rms_displacement << " gpu " << rg.rms_displacement << "; substeps " << rc.substeps << " / "
                        << rg.substeps);
      CHECK(rg.steps == 20);
      CHECK(rc.rms_displacement > 0.01);
      CHECK(diff < 1e-4);  // measured 7e-6 on lavapipe (float vs double)
      CHECK(rg.max_relative_volume_change() < 1e-6);
      CHECK(rg.kernel_seconds > 0);
    }
  }
  test::require_no_validation_messages();
}

TEST_CASE("GPU GHO flow on two materials (three interface patches, volume sums in double on the host) matches the CPU reference", "[flow][gpu]") {
  HEWMESH_REQUIRE_GPU();
  // Two half-balls of labels 2 and 1: interfaces {1,0}, {2,0}, {2,1}, junction curve fixed.
  const SurfaceMesh shape = two_half_balls();
  flow::GhoFlowParams p;
  p.steps = 20;
  SurfaceMesh cpu = shape, gpu = shape;
  const double edge = flow::flow_frame(shape).scale;
  const flow::GhoFlowReport rc = flow::smooth_surface(cpu, p);
  const flow::GhoFlowReport rg = gpu::smooth_surface_gpu(ctx, gpu, p);
  const double diff = max_difference(cpu, gpu, edge);
  INFO("max |x_gpu - x_cpu| = " << diff << " edge lengths; substeps " << rc.substeps << " / " << rg.substeps
                                << "; volume change cpu " << rc.max_relative_volume_change() << " gpu "
                                << rg.max_relative_volume_change());
  REQUIRE(rg.volume_after.size() == 2);
  CHECK(rg.steps == 20);
  CHECK(std::abs(rg.substeps - rc.substeps) <= 1);  // the plan reads the rate bound in float on the device
  CHECK(rc.rms_displacement > 0.01);
  CHECK(diff < 1e-4);
  CHECK(rg.max_relative_volume_change() < 1e-5);  // float partial sums on the device, double on the host
  test::require_no_validation_messages();
}

TEST_CASE("GPU GHO flow with volume targets matches the CPU reference and ends at the targets", "[flow][gpu]") {
  HEWMESH_REQUIRE_GPU();
  // run --head's segmentation volumes: the correction aims at given volumes, ramped in over the steps.
  const SurfaceMesh shape = two_half_balls();
  flow::GhoFlowParams p;
  p.steps = 20;
  const auto before = material_volumes(shape);
  p.target_volumes = {{1, 1.04 * before.at(1)}, {2, 0.97 * before.at(2)}};
  SurfaceMesh cpu = shape, gpu = shape;
  const double edge = flow::flow_frame(shape).scale;
  flow::smooth_surface(cpu, p);
  const flow::GhoFlowReport rg = gpu::smooth_surface_gpu(ctx, gpu, p);
  const double diff = max_difference(cpu, gpu, edge);
  INFO("max |x_gpu - x_cpu| = " << diff << " edge lengths");
  CHECK(diff < 1e-4);
  for (const auto& [mat, v] : p.target_volumes) {
    INFO("material " << mat << " gpu " << rg.volume_after.at(mat) << " target " << v);
    CHECK(std::abs(rg.volume_after.at(mat) - v) < 1e-4 * v);
  }
  test::require_no_validation_messages();
}

TEST_CASE("GPU GHO flow gives the same surface whatever the device's vertex order (valence batches)", "[flow][gpu]") {
  HEWMESH_REQUIRE_GPU();
  // Two materials, so fixed junction vertices and several valences are mixed in each run of vertices.
  const SurfaceMesh shape = two_half_balls();
  const double edge = flow::flow_frame(shape).scale;
  flow::GhoFlowParams p;
  p.steps = 10;
  SurfaceMesh identity = shape;
  const flow::GhoFlowReport r0 = gpu::smooth_surface_gpu(ctx, identity, p, 64, 0);
  REQUIRE(r0.rms_displacement > 0.01);
  for (uint32_t chunk : {16u, 1024u, 1u << 30}) {
    SurfaceMesh sorted = shape;
    const flow::GhoFlowReport r = gpu::smooth_surface_gpu(ctx, sorted, p, 64, chunk);
    const double diff = max_difference(identity, sorted, edge);
    INFO("chunk " << chunk << ": max difference " << diff << " edge lengths");
    CHECK(r.substeps == r0.substeps);
    // Each vertex sums its corners in the same order; only the host's double sums (hence the float
    // volume offsets) may round differently.
    CHECK(diff < 1e-6);
    CHECK(std::abs(r.max_relative_volume_change() - r0.max_relative_volume_change()) < 1e-7);
  }
  test::require_no_validation_messages();
}

TEST_CASE("GPU GHO flow and the float CPU path (the same kernels as C++) agree within 2e-5 edge lengths", "[flow][gpu][float]") {
  HEWMESH_REQUIRE_GPU();
  const SurfaceMesh shape = two_half_balls();
  flow::GhoFlowParams p;
  p.steps = 20;
  SurfaceMesh fl = shape, gpu = shape;
  const double edge = flow::flow_frame(shape).scale;
  const flow::GhoFlowReport rf = flow::smooth_surface_float(fl, p);
  const flow::GhoFlowReport rg = gpu::smooth_surface_gpu(ctx, gpu, p);
  const double diff = max_difference(fl, gpu, edge);
  INFO("max |x_gpu - x_float| = " << diff << " edge lengths; substeps " << rf.substeps << " / " << rg.substeps);
  CHECK(rg.substeps == rf.substeps);
  CHECK(rf.rms_displacement > 0.01);
  CHECK(diff < 2e-5);  // float both; lavapipe may contract to FMA and divides where C++ multiplies by 1/x
  test::require_no_validation_messages();
}

TEST_CASE("with the feature step, the GPU GHO flow matches the CPU reference on a turned solid", "[flow][gpu][features]") {
  HEWMESH_REQUIRE_GPU();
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
  SurfaceMesh ref = shape, gpu = shape;
  const double edge = flow::flow_frame(shape).scale;
  const flow::GhoFlowReport rr = flow::smooth_surface(ref, p);
  const flow::GhoFlowReport rg = gpu::smooth_surface_gpu(ctx, gpu, p);
  const double diff = max_difference(ref, gpu, edge);
  INFO("max |x_gpu - x_ref| = " << diff << " edge lengths; edge vertices " << rr.features.edge_vertices << " / "
                                << rg.features.edge_vertices);
  CHECK(rr.features.edge_vertices > 0);
  CHECK(rg.features.edge_vertices == rr.features.edge_vertices);
  CHECK(diff < 1e-4);
  CHECK(rg.max_relative_volume_change() < 1e-5);
  test::require_no_validation_messages();
}
