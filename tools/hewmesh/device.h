// --device for the subcommands: the choice it names, and the device it opens with the one-line fallback
// notice printed on stderr (unless --quiet) when `auto` finds no Vulkan device. The policy of which
// stage runs where is the pipeline's (hewmesh/pipeline/device_policy.h).
#pragma once
#include <hewmesh/flow/smooth_hex_interfaces.h>
#include <hewmesh/gpu/context.h>

#include <memory>

#include "commands.h"

namespace hewmesh::tool {

gpu::DeviceChoice device_choice(const GlobalOptions& g);
std::unique_ptr<gpu::Context> open_device(const GlobalOptions& g);

// The interface smoothing's surface flow under --device (pipeline::surface_flow) with the context it
// runs on, which lives as long as this object.
struct DeviceFlow {
  std::unique_ptr<gpu::Context> ctx;
  flow::SurfaceFlowFn flow;
};
DeviceFlow open_surface_flow(const GlobalOptions& g);

}  // namespace hewmesh::tool
