#include "renderer.h"

#include <hewmesh/view/shaders.h>

#include <cstring>
#include <fmt/format.h>
#include <utility>

namespace hewmesh::view {

// ---- Image ------------------------------------------------------------------------------------------

Image::Image(gpu::Context& ctx, VkFormat format, VkExtent2D extent, VkImageUsageFlags usage, VkImageAspectFlags aspect)
    : ctx_(&ctx), extent_(extent) {
  VkDevice dev = ctx.device();
  VkImageCreateInfo ii{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  ii.imageType = VK_IMAGE_TYPE_2D;
  ii.format = format;
  ii.extent = {extent.width, extent.height, 1};
  ii.mipLevels = 1;
  ii.arrayLayers = 1;
  ii.samples = VK_SAMPLE_COUNT_1_BIT;
  ii.tiling = VK_IMAGE_TILING_OPTIMAL;
  ii.usage = usage;
  ii.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  ii.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  HEWMESH_VK(vkCreateImage(dev, &ii, nullptr, &image_));
  try {
    VkMemoryRequirements req;
    vkGetImageMemoryRequirements(dev, image_, &req);
    VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    ai.allocationSize = req.size;
    ai.memoryTypeIndex = ctx.memory_type(req.memoryTypeBits, 0, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
    HEWMESH_VK(vkAllocateMemory(dev, &ai, nullptr, &memory_));
    HEWMESH_VK(vkBindImageMemory(dev, image_, memory_, 0));
    VkImageViewCreateInfo vi{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    vi.image = image_;
    vi.viewType = VK_IMAGE_VIEW_TYPE_2D;
    vi.format = format;
    vi.subresourceRange = {aspect, 0, 1, 0, 1};
    HEWMESH_VK(vkCreateImageView(dev, &vi, nullptr, &view_));
  } catch (...) {
    release();
    throw;
  }
}

Image::~Image() { release(); }

Image::Image(Image&& o) noexcept
    : ctx_(std::exchange(o.ctx_, nullptr)), image_(std::exchange(o.image_, VK_NULL_HANDLE)),
      memory_(std::exchange(o.memory_, VK_NULL_HANDLE)), view_(std::exchange(o.view_, VK_NULL_HANDLE)),
      extent_(o.extent_) {}

Image& Image::operator=(Image&& o) noexcept {
  if (this != &o) {
    release();
    ctx_ = std::exchange(o.ctx_, nullptr);
    image_ = std::exchange(o.image_, VK_NULL_HANDLE);
    memory_ = std::exchange(o.memory_, VK_NULL_HANDLE);
    view_ = std::exchange(o.view_, VK_NULL_HANDLE);
    extent_ = o.extent_;
  }
  return *this;
}

void Image::release() noexcept {
  if (!ctx_) return;
  VkDevice dev = ctx_->device();
  if (view_) vkDestroyImageView(dev, view_, nullptr);
  if (image_) vkDestroyImage(dev, image_, nullptr);
  if (memory_) vkFreeMemory(dev, memory_, nullptr);
  view_ = VK_NULL_HANDLE;
  image_ = VK_NULL_HANDLE;
  memory_ = VK_NULL_HANDLE;
  ctx_ = nullptr;
}

// ---- OneShot ----------------------------------------------------------------------------------------

OneShot::OneShot(gpu::Context& ctx) : ctx_(ctx) {
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = ctx.command_pool();
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  HEWMESH_VK(vkAllocateCommandBuffers(ctx.device(), &ai, &cmd_));
  VkFenceCreateInfo fi{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  VkResult r = vkCreateFence(ctx.device(), &fi, nullptr, &fence_);
  if (r != VK_SUCCESS) {
    vkFreeCommandBuffers(ctx.device(), ctx.command_pool(), 1, &cmd_);
    HEWMESH_VK(r);
  }
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  HEWMESH_VK(vkBeginCommandBuffer(cmd_, &bi));
}

OneShot::~OneShot() {
  vkDestroyFence(ctx_.device(), fence_, nullptr);
  vkFreeCommandBuffers(ctx_.device(), ctx_.command_pool(), 1, &cmd_);
}

void OneShot::submit() {
  HEWMESH_VK(vkEndCommandBuffer(cmd_));
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd_;
  HEWMESH_VK(vkQueueSubmit(ctx_.queue(), 1, &si, fence_));
  HEWMESH_VK(vkWaitForFences(ctx_.device(), 1, &fence_, VK_TRUE, UINT64_MAX));
}

void image_barrier(VkCommandBuffer cmd, VkImage image, VkImageLayout from, VkImageLayout to, VkAccessFlags src_access,
                   VkAccessFlags dst_access, VkPipelineStageFlags src_stage, VkPipelineStageFlags dst_stage,
                   VkImageAspectFlags aspect) {
  VkImageMemoryBarrier b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
  b.srcAccessMask = src_access;
  b.dstAccessMask = dst_access;
  b.oldLayout = from;
  b.newLayout = to;
  b.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image;
  b.subresourceRange = {aspect, 0, 1, 0, 1};
  vkCmdPipelineBarrier(cmd, src_stage, dst_stage, 0, 0, nullptr, 0, nullptr, 1, &b);
}

namespace {

// Upload tightly packed texels into a fresh sampled image (left in SHADER_READ_ONLY_OPTIMAL).
Image upload_texture(gpu::Context& ctx, VkFormat format, int w, int h, const void* data, std::size_t bytes) {
  VkExtent2D extent{static_cast<uint32_t>(w), static_cast<uint32_t>(h)};
  Image img(ctx, format, extent, VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT, VK_IMAGE_ASPECT_COLOR_BIT);
  gpu::Buffer staging(ctx, bytes, gpu::MemoryUse::HostVisible);
  staging.upload(data, bytes);
  OneShot os(ctx);
  image_barrier(os.cmd(), img.image(), VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 0,
                VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT);
  VkBufferImageCopy region{};
  region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.imageExtent = {extent.width, extent.height, 1};
  vkCmdCopyBufferToImage(os.cmd(), staging.handle(), img.image(), VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
  image_barrier(os.cmd(), img.image(), VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL,
                VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_SHADER_READ_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT);
  os.submit();
  return img;
}

VkShaderModule make_module(VkDevice dev, Shader s) {
  auto words = spirv(s);
  VkShaderModuleCreateInfo ci{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  ci.codeSize = words.size_bytes();
  ci.pCode = words.data();
  VkShaderModule m = VK_NULL_HANDLE;
  HEWMESH_VK(vkCreateShaderModule(dev, &ci, nullptr, &m));
  return m;
}

struct SlicePush {
  float rect[4];
  float window[4];  // lo, hi, opacity, has_labels
  uint32_t counts[4];
};
struct MeshPush {
  float mvp[16];  // column-major
  float light[4];
};

VkPipeline make_pipeline(VkDevice dev, VkRenderPass pass, VkPipelineLayout layout, Shader vs, Shader fs,
                         VkPrimitiveTopology topology, bool depth) {
  VkShaderModule vm = make_module(dev, vs), fm = VK_NULL_HANDLE;
  try {
    fm = make_module(dev, fs);
  } catch (...) {
    vkDestroyShaderModule(dev, vm, nullptr);
    throw;
  }
  VkPipelineShaderStageCreateInfo stages[2]{{VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO},
                                            {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO}};
  stages[0].stage = VK_SHADER_STAGE_VERTEX_BIT;
  stages[0].module = vm;
  stages[0].pName = "main";
  stages[1].stage = VK_SHADER_STAGE_FRAGMENT_BIT;
  stages[1].module = fm;
  stages[1].pName = "main";
  VkPipelineVertexInputStateCreateInfo vin{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
  VkPipelineInputAssemblyStateCreateInfo ia{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
  ia.topology = topology;
  VkPipelineViewportStateCreateInfo vp{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
  vp.viewportCount = 1;
  vp.scissorCount = 1;
  VkPipelineRasterizationStateCreateInfo rs{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
  rs.polygonMode = VK_POLYGON_MODE_FILL;
  rs.cullMode = VK_CULL_MODE_NONE;
  rs.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
  rs.lineWidth = 1.0f;
  VkPipelineMultisampleStateCreateInfo ms{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
  ms.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
  VkPipelineDepthStencilStateCreateInfo ds{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
  ds.depthTestEnable = depth;
  ds.depthWriteEnable = depth;
  ds.depthCompareOp = VK_COMPARE_OP_LESS;
  VkPipelineColorBlendAttachmentState att{};
  att.colorWriteMask = VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT |
                       VK_COLOR_COMPONENT_A_BIT;
  VkPipelineColorBlendStateCreateInfo cb{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
  cb.attachmentCount = 1;
  cb.pAttachments = &att;
  VkDynamicState dyn[] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
  VkPipelineDynamicStateCreateInfo dy{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
  dy.dynamicStateCount = 2;
  dy.pDynamicStates = dyn;
  VkGraphicsPipelineCreateInfo pi{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
  pi.stageCount = 2;
  pi.pStages = stages;
  pi.pVertexInputState = &vin;
  pi.pInputAssemblyState = &ia;
  pi.pViewportState = &vp;
  pi.pRasterizationState = &rs;
  pi.pMultisampleState = &ms;
  pi.pDepthStencilState = &ds;
  pi.pColorBlendState = &cb;
  pi.pDynamicState = &dy;
  pi.layout = layout;
  pi.renderPass = pass;
  VkPipeline p = VK_NULL_HANDLE;
  VkResult r = vkCreateGraphicsPipelines(dev, VK_NULL_HANDLE, 1, &pi, nullptr, &p);
  vkDestroyShaderModule(dev, vm, nullptr);
  vkDestroyShaderModule(dev, fm, nullptr);
  HEWMESH_VK(r);
  return p;
}

}  // namespace

// ---- Renderer ---------------------------------------------------------------------------------------

Renderer::Renderer(gpu::Context& ctx, VkFormat colour_format, VkImageLayout final_layout)
    : ctx_(ctx), dev_(ctx.device()) {
  VkFormatProperties fp{};
  vkGetPhysicalDeviceFormatProperties(ctx.physical_device(), kDepthFormat, &fp);
  if (!(fp.optimalTilingFeatures & VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT))
    fail(ErrorKind::Device, fmt::format("{}: no D32 depth attachments", ctx.info().name));
  VkAttachmentDescription att[2]{};
  att[0].format = colour_format;
  att[0].samples = VK_SAMPLE_COUNT_1_BIT;
  att[0].loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
  att[0].storeOp = VK_ATTACHMENT_STORE_OP_STORE;
  att[0].stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
  att[0].stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  att[0].initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  att[0].finalLayout = final_layout;
  att[1] = att[0];
  att[1].format = kDepthFormat;
  att[1].storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  att[1].finalLayout = VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
  VkAttachmentReference cref{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
  VkAttachmentReference dref{1, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL};
  VkSubpassDescription sub{};
  sub.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
  sub.colorAttachmentCount = 1;
  sub.pColorAttachments = &cref;
  sub.pDepthStencilAttachment = &dref;
  // In: earlier use of the attachments (a previous frame, a transfer out of them) precedes our writes.
  // Out: colour writes are visible to a following copy (readback) or presentation.
  VkSubpassDependency deps[2]{};
  deps[0].srcSubpass = VK_SUBPASS_EXTERNAL;
  deps[0].dstSubpass = 0;
  deps[0].srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT |
                         VK_PIPELINE_STAGE_TRANSFER_BIT;
  deps[0].dstStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT;
  deps[0].srcAccessMask = VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT;
  deps[0].dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT |
                          VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT;
  deps[1].srcSubpass = 0;
  deps[1].dstSubpass = VK_SUBPASS_EXTERNAL;
  deps[1].srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
  deps[1].dstStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT;
  deps[1].srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
  deps[1].dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
  VkRenderPassCreateInfo rp{VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO};
  rp.attachmentCount = 2;
  rp.pAttachments = att;
  rp.subpassCount = 1;
  rp.pSubpasses = &sub;
  rp.dependencyCount = 2;
  rp.pDependencies = deps;
  HEWMESH_VK(vkCreateRenderPass(dev_, &rp, nullptr, &pass_));
  try {
    create_pipelines();
  } catch (...) {
    release();
    throw;
  }
}

void Renderer::create_pipelines() {
  VkDescriptorSetLayoutBinding sb[3]{};
  sb[0] = {0, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr};
  sb[1] = {1, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr};
  sb[2] = {2, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr};
  VkDescriptorSetLayoutCreateInfo li{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  li.bindingCount = 3;
  li.pBindings = sb;
  HEWMESH_VK(vkCreateDescriptorSetLayout(dev_, &li, nullptr, &slice_layout_));
  VkDescriptorSetLayoutBinding mb{0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_VERTEX_BIT, nullptr};
  li.bindingCount = 1;
  li.pBindings = &mb;
  HEWMESH_VK(vkCreateDescriptorSetLayout(dev_, &li, nullptr, &mesh_layout_));

  VkPushConstantRange spc{VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(SlicePush)};
  VkPipelineLayoutCreateInfo pl{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  pl.setLayoutCount = 1;
  pl.pSetLayouts = &slice_layout_;
  pl.pushConstantRangeCount = 1;
  pl.pPushConstantRanges = &spc;
  HEWMESH_VK(vkCreatePipelineLayout(dev_, &pl, nullptr, &slice_pl_));
  VkPushConstantRange mpc{VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(MeshPush)};
  pl.pSetLayouts = &mesh_layout_;
  pl.pPushConstantRanges = &mpc;
  HEWMESH_VK(vkCreatePipelineLayout(dev_, &pl, nullptr, &mesh_pl_));

  slice_pipe_ = make_pipeline(dev_, pass_, slice_pl_, Shader::slice_vert, Shader::slice_frag,
                              VK_PRIMITIVE_TOPOLOGY_TRIANGLE_STRIP, false);
  mesh_pipe_ = make_pipeline(dev_, pass_, mesh_pl_, Shader::mesh_vert, Shader::mesh_frag,
                             VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST, true);

  VkDescriptorPoolSize sizes[2] = {{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 2}, {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 2}};
  VkDescriptorPoolCreateInfo pi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  pi.maxSets = 2;
  pi.poolSizeCount = 2;
  pi.pPoolSizes = sizes;
  HEWMESH_VK(vkCreateDescriptorPool(dev_, &pi, nullptr, &pool_));
  VkDescriptorSetLayout layouts[2] = {slice_layout_, mesh_layout_};
  VkDescriptorSet sets[2];
  VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  ai.descriptorPool = pool_;
  ai.descriptorSetCount = 2;
  ai.pSetLayouts = layouts;
  HEWMESH_VK(vkAllocateDescriptorSets(dev_, &ai, sets));
  slice_set_ = sets[0];
  legend_set_ = sets[1];

  VkSamplerCreateInfo si{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
  si.magFilter = VK_FILTER_NEAREST;
  si.minFilter = VK_FILTER_NEAREST;
  si.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
  si.addressModeU = si.addressModeV = si.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  si.maxLod = 0;
  HEWMESH_VK(vkCreateSampler(dev_, &si, nullptr, &sampler_));
}

Renderer::~Renderer() { release(); }

void Renderer::release() noexcept {
  vkDeviceWaitIdle(dev_);
  grey_ = Image();
  labels_ = Image();
  palette_ = gpu::Buffer();
  mesh_chunks_.clear();
  legend_buf_ = gpu::Buffer();
  if (mesh_pool_) vkDestroyDescriptorPool(dev_, mesh_pool_, nullptr);
  mesh_pool_ = VK_NULL_HANDLE;
  if (sampler_) vkDestroySampler(dev_, sampler_, nullptr);
  if (pool_) vkDestroyDescriptorPool(dev_, pool_, nullptr);
  if (slice_pipe_) vkDestroyPipeline(dev_, slice_pipe_, nullptr);
  if (mesh_pipe_) vkDestroyPipeline(dev_, mesh_pipe_, nullptr);
  if (slice_pl_) vkDestroyPipelineLayout(dev_, slice_pl_, nullptr);
  if (mesh_pl_) vkDestroyPipelineLayout(dev_, mesh_pl_, nullptr);
  if (slice_layout_) vkDestroyDescriptorSetLayout(dev_, slice_layout_, nullptr);
  if (mesh_layout_) vkDestroyDescriptorSetLayout(dev_, mesh_layout_, nullptr);
  if (pass_) vkDestroyRenderPass(dev_, pass_, nullptr);
  sampler_ = VK_NULL_HANDLE;
  pool_ = VK_NULL_HANDLE;
  slice_pipe_ = mesh_pipe_ = VK_NULL_HANDLE;
  slice_pl_ = mesh_pl_ = VK_NULL_HANDLE;
  slice_layout_ = mesh_layout_ = VK_NULL_HANDLE;
  pass_ = VK_NULL_HANDLE;
}

void Renderer::set_slice(const SliceImage& s) {
  vkDeviceWaitIdle(dev_);
  grey_ = upload_texture(ctx_, VK_FORMAT_R32_SFLOAT, s.width, s.height, s.grey.data(), s.grey.size() * sizeof(float));
  slice_has_labels_ = !s.labels.empty();
  // Without labels the shader never reads the label texture, but the binding must hold a valid image.
  std::vector<uint16_t> none;
  const std::vector<uint16_t>& lab = slice_has_labels_ ? s.labels : (none = std::vector<uint16_t>(s.grey.size(), 0));
  labels_ = upload_texture(ctx_, VK_FORMAT_R16_UINT, s.width, s.height, lab.data(), lab.size() * sizeof(uint16_t));
  slice_w_ = s.width;
  slice_h_ = s.height;
  slice_w_mm_ = s.width_mm;
  slice_h_mm_ = s.height_mm;
  if (palette_count_ == 0) set_palette(label_palette(1));
  write_slice_set();
}

void Renderer::set_palette(const std::vector<std::array<float, 4>>& palette) {
  vkDeviceWaitIdle(dev_);
  if (palette.empty()) fail(ErrorKind::Internal, "internal error: empty label palette");
  std::size_t bytes = palette.size() * sizeof(palette[0]);
  if (palette_.size() < bytes) palette_ = gpu::Buffer(ctx_, bytes, gpu::MemoryUse::HostVisible);
  palette_.upload(palette.data(), bytes);
  palette_count_ = static_cast<uint32_t>(palette.size());
  if (slice_w_ > 0) write_slice_set();
}

void Renderer::write_slice_set() {
  VkDescriptorImageInfo imgs[2] = {{sampler_, grey_.view(), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL},
                                   {sampler_, labels_.view(), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL}};
  VkDescriptorBufferInfo buf{palette_.handle(), 0, VK_WHOLE_SIZE};
  VkWriteDescriptorSet w[3]{};
  for (int i = 0; i < 3; ++i) {
    w[i].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
    w[i].dstSet = slice_set_;
    w[i].dstBinding = static_cast<uint32_t>(i);
    w[i].descriptorCount = 1;
    w[i].descriptorType = i < 2 ? VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  }
  w[0].pImageInfo = &imgs[0];
  w[1].pImageInfo = &imgs[1];
  w[2].pBufferInfo = &buf;
  vkUpdateDescriptorSets(dev_, 3, w, 0, nullptr);
}

void Renderer::set_mesh(const MeshDraw& m) {
  vkDeviceWaitIdle(dev_);
  mesh_bounds_ = m.bounds;
  mesh_bounds_set_ = !m.bounds.isEmpty();
  auto write_set = [&](VkDescriptorSet set, const gpu::Buffer& b) {
    VkDescriptorBufferInfo bi{b.handle(), 0, VK_WHOLE_SIZE};
    VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    w.dstSet = set;
    w.dstBinding = 0;
    w.descriptorCount = 1;
    w.descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    w.pBufferInfo = &bi;
    vkUpdateDescriptorSets(dev_, 1, &w, 0, nullptr);
  };
  mesh_chunks_.clear();
  if (mesh_pool_) vkDestroyDescriptorPool(dev_, mesh_pool_, nullptr);
  mesh_pool_ = VK_NULL_HANDLE;
  if (!m.vertices.empty()) {
    // Whole triangles per chunk, each chunk within one binding's range (and 64 MiB at most).
    VkDeviceSize range = std::min<VkDeviceSize>(ctx_.info().max_storage_buffer_range, max_chunk_bytes_);
    std::size_t per_chunk = std::max<std::size_t>(3, range / sizeof(MeshVertex) / 3 * 3);
    std::size_t n_chunks = (m.vertices.size() + per_chunk - 1) / per_chunk;
    VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, static_cast<uint32_t>(n_chunks)};
    VkDescriptorPoolCreateInfo pi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    pi.maxSets = static_cast<uint32_t>(n_chunks);
    pi.poolSizeCount = 1;
    pi.pPoolSizes = &size;
    HEWMESH_VK(vkCreateDescriptorPool(dev_, &pi, nullptr, &mesh_pool_));
    for (std::size_t first = 0; first < m.vertices.size(); first += per_chunk) {
      std::size_t count = std::min(per_chunk, m.vertices.size() - first);
      MeshChunk c;
      c.vertices = static_cast<uint32_t>(count);
      c.buffer = gpu::Buffer(ctx_, count * sizeof(MeshVertex), gpu::MemoryUse::DeviceLocal);
      c.buffer.upload(m.vertices.data() + first, count * sizeof(MeshVertex));
      VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
      ai.descriptorPool = mesh_pool_;
      ai.descriptorSetCount = 1;
      ai.pSetLayouts = &mesh_layout_;
      HEWMESH_VK(vkAllocateDescriptorSets(dev_, &ai, &c.set));
      write_set(c.set, c.buffer);
      mesh_chunks_.push_back(std::move(c));
    }
  }
  auto legend = legend_bar(m.colour_by);
  legend_vertices_ = static_cast<uint32_t>(legend.size());
  if (legend_vertices_ > 0) {
    std::size_t bytes = legend.size() * sizeof(MeshVertex);
    legend_buf_ = gpu::Buffer(ctx_, bytes, gpu::MemoryUse::HostVisible);
    legend_buf_.upload(legend.data(), bytes);
    write_set(legend_set_, legend_buf_);
  }
}

void Renderer::begin_and_draw(VkCommandBuffer cmd, VkFramebuffer fb, VkExtent2D extent, const FrameParams& p) {
  VkClearValue clear[2]{};
  clear[0].color = {{p.background[0], p.background[1], p.background[2], 1.0f}};
  clear[1].depthStencil = {1.0f, 0};
  VkRenderPassBeginInfo bi{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
  bi.renderPass = pass_;
  bi.framebuffer = fb;
  bi.renderArea = {{0, 0}, extent};
  bi.clearValueCount = 2;
  bi.pClearValues = clear;
  vkCmdBeginRenderPass(cmd, &bi, VK_SUBPASS_CONTENTS_INLINE);
  VkViewport vp{0, 0, static_cast<float>(extent.width), static_cast<float>(extent.height), 0, 1};
  VkRect2D sc{{0, 0}, extent};
  vkCmdSetViewport(cmd, 0, 1, &vp);
  vkCmdSetScissor(cmd, 0, 1, &sc);
  const double aspect = static_cast<double>(extent.width) / std::max(1u, extent.height);
  if (p.view != ViewKind::ThreeD) {
    if (slice_w_ == 0) return;
    SlicePush push{};
    auto r = slice_rect(slice_w_mm_, slice_h_mm_, aspect, p.zoom, p.pan_x, p.pan_y);
    std::memcpy(push.rect, r.data(), sizeof(push.rect));
    push.window[0] = p.window[0];
    push.window[1] = p.window[1] > p.window[0] ? p.window[1] : p.window[0] + 1;
    push.window[2] = p.opacity;
    push.window[3] = slice_has_labels_ && p.opacity > 0 ? 1.0f : 0.0f;
    push.counts[0] = palette_count_;
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, slice_pipe_);
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, slice_pl_, 0, 1, &slice_set_, 0, nullptr);
    vkCmdPushConstants(cmd, slice_pl_, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(push), &push);
    vkCmdDraw(cmd, 4, 1, 0, 0);
    return;
  }
  if (mesh_chunks_.empty()) return;
  MeshPush push{};
  Eigen::Vector3f eye;
  Eigen::Matrix4f mvp = view_projection(p.camera, mesh_bounds_, aspect, &eye);
  std::memcpy(push.mvp, mvp.data(), sizeof(push.mvp));
  push.light[0] = eye[0];
  push.light[1] = eye[1];
  push.light[2] = eye[2];
  push.light[3] = p.edges;
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, mesh_pipe_);
  vkCmdPushConstants(cmd, mesh_pl_, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(push), &push);
  for (const auto& c : mesh_chunks_) {
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, mesh_pl_, 0, 1, &c.set, 0, nullptr);
    vkCmdDraw(cmd, c.vertices, 1, 0, 0);
  }
  if (legend_vertices_ > 0) {
    MeshPush lp{};
    Eigen::Matrix4f id = Eigen::Matrix4f::Identity();
    std::memcpy(lp.mvp, id.data(), sizeof(lp.mvp));
    lp.light[2] = 1.0f;
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, mesh_pl_, 0, 1, &legend_set_, 0, nullptr);
    vkCmdPushConstants(cmd, mesh_pl_, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(lp), &lp);
    vkCmdDraw(cmd, legend_vertices_, 1, 0, 0);
  }
}

}  // namespace hewmesh::view
