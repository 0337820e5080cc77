// Shared by the viewer tests: one validated graphics context per process, generated meshes and volumes,
// and pixel helpers.
#pragma once
#include <catch2/catch.hpp>
#include <hewmesh/gpu/context.h>
#include <hewmesh/picture/png_image.h>
#include <hewmesh/tet_mesh.h>
#include <hewmesh/volume.h>

#include <array>
#include <functional>

#include "test_support.h"

namespace hewmesh::test {

// A graphics-queue context with validation on, or null when there is no Vulkan device.
gpu::Context* graphics_context();
// Fails the current test if the validation layer said anything since the last call.
void require_quiet_validation(const gpu::Context& ctx);

// nx × ny × nz cubes of edge h from the origin, 6 positively oriented tets each (Kuhn subdivision);
// each tet's material is material(centroid).
TetMesh box_mesh(int nx, int ny, int nz, double h, const std::function<uint16_t(const Eigen::Vector3d&)>& material);

// Channel-wise distance to a colour.
int colour_distance(const picture::RgbImage& img, int x, int y, std::array<uint8_t, 3> c);
// The fraction of pixels in [x0, x1) × [y0, y1) within tol of colour c.
double fraction_near(const picture::RgbImage& img, int x0, int y0, int x1, int y1, std::array<uint8_t, 3> c, int tol);

}  // namespace hewmesh::test

#define HEWMESH_REQUIRE_GRAPHICS()                                                  \
  ::hewmesh::gpu::Context* gctx_ptr = ::hewmesh::test::graphics_context();          \
  if (!gctx_ptr) HEWMESH_SKIP_NO_DEVICE("no Vulkan device (install mesa-vulkan-drivers)");    \
  [[maybe_unused]] ::hewmesh::gpu::Context& gctx = *gctx_ptr
