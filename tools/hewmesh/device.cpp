#include "device.h"

#include <hewmesh/pipeline/device_policy.h>

#include "terminal.h"

namespace hewmesh::tool {

gpu::DeviceChoice device_choice(const GlobalOptions& g) { return gpu::parse_device_choice(g.device); }

std::unique_ptr<gpu::Context> open_device(const GlobalOptions& g) {
  std::string line;
  auto ctx = pipeline::open_device(device_choice(g), &line);
  if (!line.empty()) notice(g, line);
  return ctx;
}

DeviceFlow open_surface_flow(const GlobalOptions& g) {
  DeviceFlow d;
  d.ctx = open_device(g);
  d.flow = pipeline::surface_flow(device_choice(g), d.ctx.get());
  return d;
}

}  // namespace hewmesh::tool
