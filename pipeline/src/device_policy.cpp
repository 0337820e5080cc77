#include <hewmesh/pipeline/device_policy.h>

#include <hewmesh/flow/gho_flow_float.h>
#include <hewmesh/gpu/flow_gpu.h>

namespace hewmesh::pipeline {

std::unique_ptr<gpu::Context> open_device(gpu::DeviceChoice choice, std::string* notice) {
  std::string line;
  auto ctx = gpu::open_compute(choice, &line);
  if (notice) *notice = line;
  return ctx;
}

gpu::Context* segmentation_device(gpu::DeviceChoice choice, gpu::Context* ctx) {
  if (ctx && choice == gpu::DeviceChoice::Auto && ctx->info().type == "cpu") return nullptr;
  return ctx;
}

bool flow_on_device(gpu::DeviceChoice choice, const gpu::Context* ctx) {
  return ctx && !(choice == gpu::DeviceChoice::Auto && ctx->info().type == "cpu");
}

flow::SurfaceFlowFn surface_flow(gpu::DeviceChoice choice, gpu::Context* ctx) {
  if (flow_on_device(choice, ctx))
    return [ctx](SurfaceMesh& s, const flow::GhoFlowParams& fp, const Progress& pr) {
      return gpu::smooth_surface_gpu(*ctx, s, fp, 64, 1024, pr);  // the default workgroup and vertex order
    };
  if (ctx) return [](SurfaceMesh& s, const flow::GhoFlowParams& fp, const Progress& pr) { return flow::smooth_surface_float(s, fp, 1024, pr); };
  return [](SurfaceMesh& s, const flow::GhoFlowParams& fp, const Progress& pr) { return flow::smooth_surface(s, fp, pr); };
}

std::string device_label(const gpu::Context* ctx) { return ctx ? ctx->info().name : "cpu-reference"; }

}  // namespace hewmesh::pipeline
