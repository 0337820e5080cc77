#include <hewmesh/gpu/kernel.h>
#include <hewmesh/shaders/registry.h>

#include <fmt/format.h>
#include <vector>

namespace hewmesh::gpu {

Kernel::Kernel(Context& ctx, shaders::Kernel id, const KernelLayout& layout)
    : ctx_(&ctx), spec_(layout), name_(shaders::name(id)) {
  if (layout.workgroup_size == 0 || layout.workgroup_size > ctx.info().max_workgroup_invocations)
    fail(ErrorKind::Device, fmt::format("kernel {}: workgroup size {} not supported by {} (max {})", name_,
                                        layout.workgroup_size, ctx.info().name, ctx.info().max_workgroup_invocations));
  VkDevice dev = ctx.device();
  try {
    auto words = shaders::spirv(id);
    VkShaderModuleCreateInfo mi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    mi.codeSize = words.size_bytes();
    mi.pCode = words.data();
    HEWMESH_VK(vkCreateShaderModule(dev, &mi, nullptr, &module_));

    std::vector<VkDescriptorSetLayoutBinding> bindings(layout.storage_buffers);
    for (uint32_t i = 0; i < layout.storage_buffers; ++i)
      bindings[i] = {i, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
    VkDescriptorSetLayoutCreateInfo si{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    si.bindingCount = layout.storage_buffers;
    si.pBindings = bindings.data();
    HEWMESH_VK(vkCreateDescriptorSetLayout(dev, &si, nullptr, &set_layout_));

    VkPushConstantRange pc{VK_SHADER_STAGE_COMPUTE_BIT, 0, layout.push_constant_bytes};
    VkPipelineLayoutCreateInfo li{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    li.setLayoutCount = 1;
    li.pSetLayouts = &set_layout_;
    li.pushConstantRangeCount = layout.push_constant_bytes ? 1 : 0;
    li.pPushConstantRanges = &pc;
    HEWMESH_VK(vkCreatePipelineLayout(dev, &li, nullptr, &layout_));

    VkSpecializationMapEntry entry{0, 0, sizeof(uint32_t)};
    VkSpecializationInfo spec{1, &entry, sizeof(uint32_t), &spec_.workgroup_size};
    VkComputePipelineCreateInfo pi{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
    pi.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
    pi.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    pi.stage.module = module_;
    pi.stage.pName = "main";
    pi.stage.pSpecializationInfo = &spec;
    pi.layout = layout_;
    HEWMESH_VK(vkCreateComputePipelines(dev, VK_NULL_HANDLE, 1, &pi, nullptr, &pipeline_));
  } catch (...) {
    release();
    throw;
  }
}

Kernel::~Kernel() { release(); }

void Kernel::release() noexcept {
  VkDevice dev = ctx_->device();
  if (pipeline_) vkDestroyPipeline(dev, pipeline_, nullptr);
  if (layout_) vkDestroyPipelineLayout(dev, layout_, nullptr);
  if (set_layout_) vkDestroyDescriptorSetLayout(dev, set_layout_, nullptr);
  if (module_) vkDestroyShaderModule(dev, module_, nullptr);
  pipeline_ = VK_NULL_HANDLE;
  layout_ = VK_NULL_HANDLE;
  set_layout_ = VK_NULL_HANDLE;
  module_ = VK_NULL_HANDLE;
}

uint32_t Kernel::groups_for(uint64_t n) const {
  uint64_t g = (n + spec_.workgroup_size - 1) / spec_.workgroup_size;
  if (g > ctx_->info().max_workgroup_count_x)
    fail(ErrorKind::Internal, fmt::format("kernel {}: {} workgroups exceed the device limit {}; tile the dispatch", name_,
                                          g, ctx_->info().max_workgroup_count_x));
  return static_cast<uint32_t>(g);
}

}  // namespace hewmesh::gpu
