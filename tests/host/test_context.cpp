// The Vulkan layer: device survey, context creation with validation, buffers round-trip.
#include <catch2/catch.hpp>
#include <hewmesh/gpu/buffer.h>
#include <hewmesh/gpu/context.h>
#include <hewmesh/gpu/submit.h>

#include <numeric>
#include <vector>

#include "gpu_test_context.h"

using namespace hewmesh;

TEST_CASE("device choice strings parse and bad ones are refused", "[gpu]") {
  CHECK(gpu::parse_device_choice("auto") == gpu::DeviceChoice::Auto);
  CHECK(gpu::parse_device_choice("gpu") == gpu::DeviceChoice::Gpu);
  CHECK(gpu::parse_device_choice("cpu") == gpu::DeviceChoice::Cpu);
  CHECK_THROWS_AS(gpu::parse_device_choice("tpu"), Error);
}

TEST_CASE("device choice cpu never opens Vulkan", "[gpu]") {
  std::string notice;
  auto ctx = gpu::open_compute(gpu::DeviceChoice::Cpu, &notice);
  CHECK(ctx == nullptr);
  auto s = gpu::survey_devices(gpu::DeviceChoice::Cpu);
  CHECK(s.devices.empty());
  CHECK_FALSE(s.loader_ok);
}

TEST_CASE("the chosen device has a compute queue and the limits hewmesh relies on", "[gpu]") {
  HEWMESH_REQUIRE_GPU();
  const auto& d = ctx.info();
  CHECK(d.compute_queue_family != UINT32_MAX);
  CHECK(d.max_storage_buffer_range >= (uint64_t(1) << 27));
  CHECK(ctx.max_binding_bytes() <= d.max_storage_buffer_range);
  CHECK(ctx.max_binding_bytes() % d.min_storage_buffer_offset_alignment == 0);
  CHECK(d.max_workgroup_invocations >= 256);
  CHECK(ctx.validation_enabled());
  test::require_no_validation_messages();
}

TEST_CASE("device-local and host-visible buffers round-trip their contents", "[gpu]") {
  HEWMESH_REQUIRE_GPU();
  for (auto use : {gpu::MemoryUse::DeviceLocal, gpu::MemoryUse::HostVisible}) {
    std::vector<uint32_t> v(100003);
    std::iota(v.begin(), v.end(), 7u);
    gpu::TypedBuffer<uint32_t> b(ctx, v.size(), use);
    b.upload(v);
    CHECK(b.download() == v);
    b.fill_zero();
    CHECK(b.download() == std::vector<uint32_t>(v.size(), 0u));
  }
  test::require_no_validation_messages();
}

TEST_CASE("the validation layer's messages are captured, so a misuse of Vulkan fails the tests", "[gpu]") {
  HEWMESH_REQUIRE_GPU();
  (void)ctx;
  // A separate validated context, so the deliberate error does not reach the shared one.
  gpu::Context own(gpu::ContextOptions{gpu::DeviceChoice::Auto, true});
  REQUIRE(own.validation_enabled());
  gpu::TypedBuffer<uint32_t> b(own, 64, gpu::MemoryUse::DeviceLocal);
  {
    gpu::Recorder rec(own);
    rec.fill(b, 0, 2, 8);  // vkCmdFillBuffer offset must be a multiple of 4: a validation error
    // Not submitted: the recorder is destroyed with the bad command unsubmitted.
  }
  CHECK(own.validation_message_count() >= 1);
  auto msgs = own.validation_messages();
  REQUIRE_FALSE(msgs.empty());
  CHECK(msgs[0].find("validation error") != std::string::npos);
}
