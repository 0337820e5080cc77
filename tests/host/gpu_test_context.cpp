#include "gpu_test_context.h"

#include <sstream>

namespace hewmesh::test {

namespace {
std::size_t g_seen = 0;
}

gpu::Context* gpu_context() {
  static std::unique_ptr<gpu::Context> ctx = [] {
    auto survey = gpu::survey_devices(gpu::DeviceChoice::Auto);
    if (survey.chosen < 0) return std::unique_ptr<gpu::Context>();
    return std::make_unique<gpu::Context>(gpu::ContextOptions{gpu::DeviceChoice::Auto, true});
  }();
  return ctx.get();
}

void require_no_validation_messages() {
  gpu::Context* ctx = gpu_context();
  if (!ctx) return;
  auto msgs = ctx->validation_messages();
  std::ostringstream all;
  for (std::size_t i = g_seen; i < msgs.size(); ++i) all << msgs[i] << "\n";
  std::size_t fresh = msgs.size() - g_seen;
  g_seen = msgs.size();
  INFO(all.str());
  REQUIRE(ctx->validation_enabled());
  REQUIRE(fresh == 0);
}

}  // namespace hewmesh::test
