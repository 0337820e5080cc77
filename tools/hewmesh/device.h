// Device selection for subcommands: turns --device into a Vulkan context or the CPU path, printing the
// one-line fallback notice on stderr when `auto` finds no Vulkan device.
#pragma once
#include <hewmesh/gpu/context.h>

#include <memory>

#include "commands.h"

namespace hewmesh::tool {

std::unique_ptr<gpu::Context> open_device(const GlobalOptions& g);
// "cpu-reference" or the Vulkan device name, for reports.
std::string device_label(const gpu::Context* ctx);

}  // namespace hewmesh::tool
