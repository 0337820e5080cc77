// A validated Vulkan context for host tests: validation layers on, and a check that the layer said
// nothing. Tests that need Vulkan skip (exit 77 under ctest) when no device exists.
#pragma once
#include <catch2/catch.hpp>
#include <hewmesh/gpu/context.h>

#include <memory>

#include "test_support.h"

namespace hewmesh::test {

// The shared context (created once per process with validation on), or null if there is no device.
gpu::Context* gpu_context();

// Fails the current test if the validation layer reported anything since the last call.
void require_no_validation_messages();

}  // namespace hewmesh::test

#define HEWMESH_REQUIRE_GPU()                                                 \
  ::hewmesh::gpu::Context* ctx_ptr = ::hewmesh::test::gpu_context();          \
  if (!ctx_ptr) HEWMESH_SKIP_NO_DEVICE("no Vulkan device (install mesa-vulkan-drivers)"); \
  ::hewmesh::gpu::Context& ctx = *ctx_ptr
