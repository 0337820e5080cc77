// Device selection for subcommands: turns --device into a Vulkan context or the CPU path, printing the
// one-line fallback notice on stderr when `auto` finds no Vulkan device.
#pragma once
#include <hewmesh/gpu/context.h>

#include <memory>

#include "commands.h"

namespace hewmesh::tool {

std::unique_ptr<gpu::Context> open_device(const GlobalOptions& g);
// The context segmentation runs on: under --device auto, not a CPU-type Vulkan device (lavapipe): there
// the CPU reference segments ch2bet in 3.2 s against lavapipe's 5.5-8.5 s on two cores (the flow's kernels
// are the other way round, 9.7 s against 11.8 s); --device gpu keeps it on the Vulkan device.
gpu::Context* segmentation_device(const GlobalOptions& g, gpu::Context* ctx);
// "cpu-reference" or the Vulkan device name, for reports.
std::string device_label(const gpu::Context* ctx);

}  // namespace hewmesh::tool
