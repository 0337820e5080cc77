// Draws the viewer's scene with Vulkan graphics pipelines on the host layer's Context (opened with
// ContextOptions::graphics): a slice as a textured quad (viewer/shaders/slice.*: windowing and label
// blending as render_slice does it) or the mesh's visible faces (viewer/shaders/mesh.*: flat, two-sided
// Lambert under a headlight, element edges) with the quality legend. One render pass with a colour and a
// D32 depth attachment; the target (offscreen image or swapchain) owns the framebuffers.
#pragma once
#include <vulkan/vulkan.h>

#include <hewmesh/gpu/buffer.h>
#include <hewmesh/gpu/context.h>

#include "scene.h"

#include <array>
#include <memory>
#include <optional>
#include <vector>

namespace hewmesh::view {

// An image with its own memory and a view (RAII).
class Image {
 public:
  Image() = default;
  Image(gpu::Context& ctx, VkFormat format, VkExtent2D extent, VkImageUsageFlags usage, VkImageAspectFlags aspect);
  ~Image();
  Image(Image&& o) noexcept;
  Image& operator=(Image&& o) noexcept;
  Image(const Image&) = delete;
  Image& operator=(const Image&) = delete;
  VkImage image() const { return image_; }
  VkImageView view() const { return view_; }
  VkExtent2D extent() const { return extent_; }

 private:
  void release() noexcept;
  gpu::Context* ctx_ = nullptr;
  VkImage image_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkImageView view_ = VK_NULL_HANDLE;
  VkExtent2D extent_{};
};

// Records into a fresh primary command buffer from the context's pool; submit() waits for completion.
class OneShot {
 public:
  explicit OneShot(gpu::Context& ctx);
  ~OneShot();
  OneShot(const OneShot&) = delete;
  OneShot& operator=(const OneShot&) = delete;
  VkCommandBuffer cmd() const { return cmd_; }
  void submit();

 private:
  gpu::Context& ctx_;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
};

void image_barrier(VkCommandBuffer cmd, VkImage image, VkImageLayout from, VkImageLayout to, VkAccessFlags src_access,
                   VkAccessFlags dst_access, VkPipelineStageFlags src_stage, VkPipelineStageFlags dst_stage,
                   VkImageAspectFlags aspect = VK_IMAGE_ASPECT_COLOR_BIT);

struct FrameParams {
  ViewKind view = ViewKind::Axial;
  std::array<float, 2> window{0, 1};  // grey window [lo, hi]
  float opacity = 0.45f;              // label blend weight (0: labels off)
  double zoom = 1, pan_x = 0, pan_y = 0;  // slice views
  Camera camera;                      // 3D view
  float edges = 0.6f;                 // element-edge darkening, 0..1
  std::array<float, 3> background{0.08f, 0.08f, 0.10f};
};

class Renderer {
 public:
  static constexpr VkFormat kDepthFormat = VK_FORMAT_D32_SFLOAT;
  // final_layout: the colour attachment's layout after the pass (TRANSFER_SRC for readback, PRESENT_SRC).
  Renderer(gpu::Context& ctx, VkFormat colour_format, VkImageLayout final_layout);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  VkRenderPass render_pass() const { return pass_; }
  gpu::Context& context() const { return ctx_; }
  // Replace what is drawn (waits for the device to be idle first).
  void set_slice(const SliceImage& slice);
  void set_palette(const std::vector<std::array<float, 4>>& palette);  // label l -> rgba, a = 0 hidden
  void set_mesh(const MeshDraw& mesh);
  // Upper bound of one draw chunk's vertex buffer (default 64 MiB, never above the device's storage-buffer
  // range); takes effect at the next set_mesh.
  void set_max_chunk_bytes(std::size_t bytes) { max_chunk_bytes_ = bytes; }
  bool has_slice() const { return slice_w_ > 0; }
  bool has_mesh() const { return !mesh_chunks_.empty() || mesh_bounds_set_; }

  // Begin the render pass on framebuffer fb (cleared to params.background), draw the view, and leave the
  // pass open so overlays (ImGui) can draw into it; end it with vkCmdEndRenderPass.
  void begin_and_draw(VkCommandBuffer cmd, VkFramebuffer fb, VkExtent2D extent, const FrameParams& params);

 private:
  void create_pipelines();
  void release() noexcept;
  void write_slice_set();
  gpu::Context& ctx_;
  VkDevice dev_;
  VkRenderPass pass_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout slice_layout_ = VK_NULL_HANDLE, mesh_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout slice_pl_ = VK_NULL_HANDLE, mesh_pl_ = VK_NULL_HANDLE;
  VkPipeline slice_pipe_ = VK_NULL_HANDLE, mesh_pipe_ = VK_NULL_HANDLE;
  VkDescriptorPool pool_ = VK_NULL_HANDLE;
  VkDescriptorSet slice_set_ = VK_NULL_HANDLE, legend_set_ = VK_NULL_HANDLE;
  VkSampler sampler_ = VK_NULL_HANDLE;
  Image grey_, labels_;
  gpu::Buffer palette_, legend_buf_;
  // The mesh's triangles in chunks that each fit one storage-buffer binding (lavapipe: 128 MiB), each with
  // its own descriptor set from mesh_pool_ (remade by set_mesh).
  struct MeshChunk {
    gpu::Buffer buffer;
    VkDescriptorSet set = VK_NULL_HANDLE;
    uint32_t vertices = 0;
  };
  std::vector<MeshChunk> mesh_chunks_;
  VkDescriptorPool mesh_pool_ = VK_NULL_HANDLE;
  std::size_t max_chunk_bytes_ = std::size_t{64} << 20;
  uint32_t palette_count_ = 0;
  int slice_w_ = 0, slice_h_ = 0;
  double slice_w_mm_ = 0, slice_h_mm_ = 0;
  bool slice_has_labels_ = false;
  uint32_t legend_vertices_ = 0;
  bool mesh_bounds_set_ = false;
  Eigen::AlignedBox3d mesh_bounds_;
};

}  // namespace hewmesh::view
