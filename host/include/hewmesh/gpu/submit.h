// Recording and submitting compute work. A Recorder owns one command buffer: dispatches (each with its
// own descriptor set of buffer bindings and push constants), explicit barriers, copies and fills, then
// submit_and_wait() submits once, waits on a fence and returns the device time of every labelled
// dispatch from timestamp queries (not host wall clocks).
#pragma once
#include <vulkan/vulkan.h>

#include <hewmesh/gpu/buffer.h>
#include <hewmesh/gpu/context.h>
#include <hewmesh/gpu/kernel.h>

#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

namespace hewmesh::gpu {

// A buffer bound to one binding: [offset, offset + range) of it (range VK_WHOLE_SIZE = to the end).
struct Binding {
  const Buffer* buffer = nullptr;
  VkDeviceSize offset = 0;
  VkDeviceSize range = VK_WHOLE_SIZE;
  Binding(const Buffer& b, VkDeviceSize off = 0, VkDeviceSize len = VK_WHOLE_SIZE) : buffer(&b), offset(off), range(len) {}
};

struct DispatchTime {
  std::string label;
  double seconds = 0;
};

struct Timings {
  std::vector<DispatchTime> dispatches;  // in recording order; empty when the queue has no timestamps
  bool available = false;
  double total_seconds() const;
  double seconds(std::string_view label) const;  // sum over dispatches with this label
};

class Recorder {
 public:
  explicit Recorder(Context& ctx);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  void dispatch(const Kernel& k, std::initializer_list<Binding> bindings, const void* push, std::size_t push_bytes,
                uint32_t groups_x, uint32_t groups_y = 1, uint32_t groups_z = 1, std::string_view label = {});
  template <class P>
  void dispatch(const Kernel& k, std::initializer_list<Binding> bindings, const P& push, uint32_t groups_x,
                std::string_view label = {}) {
    dispatch(k, bindings, &push, sizeof(P), groups_x, 1, 1, label);
  }
  // Make compute writes visible to later compute reads/writes and transfers (and transfer writes to compute).
  void barrier();
  void copy(const Buffer& src, const Buffer& dst, VkDeviceSize bytes, VkDeviceSize src_offset = 0,
            VkDeviceSize dst_offset = 0);
  void fill(const Buffer& dst, uint32_t value, VkDeviceSize offset = 0, VkDeviceSize bytes = VK_WHOLE_SIZE);
  // Submit everything recorded, wait, and return the dispatch timings. The recorder can then be reused.
  Timings submit_and_wait();

 private:
  void begin();
  VkDescriptorSet allocate_set(VkDescriptorSetLayout layout);
  void release() noexcept;
  Context& ctx_;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  std::vector<VkDescriptorPool> pools_;
  std::size_t pool_used_ = 0;  // sets allocated from pools_.back()
  std::vector<VkQueryPool> queries_;
  std::vector<std::string> labels_;
  bool recording_ = false;
};

}  // namespace hewmesh::gpu
