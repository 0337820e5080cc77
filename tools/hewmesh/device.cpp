#include "device.h"

#include <cstdio>

namespace hewmesh::tool {

std::unique_ptr<gpu::Context> open_device(const GlobalOptions& g) {
  std::string notice;
  auto ctx = gpu::open_compute(gpu::parse_device_choice(g.device), &notice);
  if (!notice.empty() && !g.quiet) std::fprintf(stderr, "%s\n", notice.c_str());
  return ctx;
}

gpu::Context* segmentation_device(const GlobalOptions& g, gpu::Context* ctx) {
  if (ctx && g.device == "auto" && ctx->info().type == "cpu") return nullptr;
  return ctx;
}

std::string device_label(const gpu::Context* ctx) { return ctx ? ctx->info().name : "cpu-reference"; }

}  // namespace hewmesh::tool
