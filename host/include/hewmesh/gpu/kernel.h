// A compute kernel: the SPIR-V module of one embedded shader, its descriptor-set layout (N storage
// buffers at bindings 0..N-1 of set 0), push-constant range and pipeline. The workgroup size is the
// shader's specialisation constant 0 (`layout(local_size_x_id = 0) in;`), fixed at creation.
#pragma once
#include <vulkan/vulkan.h>

#include <hewmesh/gpu/context.h>

#include <cstdint>
#include <string>

namespace hewmesh::shaders {
enum class Kernel : int;
}

namespace hewmesh::gpu {

struct KernelLayout {
  uint32_t storage_buffers = 1;
  uint32_t push_constant_bytes = 0;
  uint32_t workgroup_size = 256;
};

class Kernel {
 public:
  Kernel(Context& ctx, shaders::Kernel id, const KernelLayout& layout);
  ~Kernel();
  Kernel(const Kernel&) = delete;
  Kernel& operator=(const Kernel&) = delete;

  VkPipeline pipeline() const { return pipeline_; }
  VkPipelineLayout pipeline_layout() const { return layout_; }
  VkDescriptorSetLayout set_layout() const { return set_layout_; }
  const KernelLayout& layout() const { return spec_; }
  uint32_t workgroup_size() const { return spec_.workgroup_size; }
  const std::string& name() const { return name_; }
  // Workgroups needed to cover n items with one item per invocation.
  uint32_t groups_for(uint64_t n) const;

 private:
  void release() noexcept;
  Context* ctx_;
  KernelLayout spec_;
  std::string name_;
  VkShaderModule module_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
};

}  // namespace hewmesh::gpu
