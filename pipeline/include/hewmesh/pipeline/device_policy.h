// The device policy of every command and of the pipeline: which compute device a device choice opens,
// and which stage runs on it. Under Auto a CPU-type Vulkan device (lavapipe) is used only where it is
// the faster path; Gpu keeps every stage on the Vulkan device; Cpu never opens Vulkan.
#pragma once
#include <hewmesh/flow/smooth_hex_interfaces.h>
#include <hewmesh/gpu/context.h>

#include <memory>
#include <string>

namespace hewmesh::pipeline {

// The compute context for choice: a GPU, else (Auto) a CPU-type Vulkan device, else null (Cpu, or Auto
// without a usable Vulkan device). *notice (may be null) gets the one-line fallback notice for the person
// when Auto found no device, else is cleared. Throws Error(Device) for Gpu without a Vulkan device.
std::unique_ptr<gpu::Context> open_device(gpu::DeviceChoice choice, std::string* notice);

// The context segmentation runs on: null under Auto on a CPU-type device (the CPU reference is faster
// there), else ctx.
gpu::Context* segmentation_device(gpu::DeviceChoice choice, gpu::Context* ctx);

// Whether the GHO surface flow runs on ctx: not under Auto on a CPU-type device, where the device
// kernels' float arithmetic compiled as C++ (flow/gho_flow_float.h) is the faster path.
bool flow_on_device(gpu::DeviceChoice choice, const gpu::Context* ctx);

// The surface flow for interface smoothing: smooth_surface_gpu on ctx when flow_on_device, else
// smooth_surface_float when ctx is a CPU-type device under Auto, else (no ctx) the double CPU reference
// smooth_surface. The returned function keeps a pointer to ctx, which must outlive it.
flow::SurfaceFlowFn surface_flow(gpu::DeviceChoice choice, gpu::Context* ctx);

// "cpu-reference" or the Vulkan device's name, for reports.
std::string device_label(const gpu::Context* ctx);

}  // namespace hewmesh::pipeline
