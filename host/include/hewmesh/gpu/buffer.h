// GPU buffers. A Buffer is one VkBuffer with its own memory; DeviceLocal buffers live in device memory and
// are filled/read through a staging buffer, except where device memory is also host-visible (lavapipe,
// resizable BAR), in which case they are mapped directly. HostVisible buffers are always mapped.
// Buffers bigger than one storage binding (lavapipe: 128 MiB) are bound in tiles: see Binding and
// Context::max_binding_bytes().
#pragma once
#include <vulkan/vulkan.h>

#include <hewmesh/gpu/context.h>

#include <algorithm>
#include <cstddef>
#include <span>
#include <vector>

namespace hewmesh::gpu {

enum class MemoryUse { DeviceLocal, HostVisible };

class Buffer {
 public:
  Buffer() = default;
  Buffer(Context& ctx, VkDeviceSize bytes, MemoryUse use = MemoryUse::DeviceLocal);
  ~Buffer();
  Buffer(Buffer&& o) noexcept;
  Buffer& operator=(Buffer&& o) noexcept;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  VkBuffer handle() const { return buffer_; }
  VkDeviceSize size() const { return size_; }
  bool host_mapped() const { return mapped_ != nullptr; }

  // Copy bytes between host memory and [offset, offset + bytes) of the buffer (waits for completion).
  void upload(const void* src, std::size_t bytes, std::size_t offset = 0);
  void download(void* dst, std::size_t bytes, std::size_t offset = 0) const;
  void fill_zero();

 private:
  void release() noexcept;
  void staged_copy(void* host, std::size_t bytes, std::size_t offset, bool to_device) const;
  Context* ctx_ = nullptr;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkDeviceSize size_ = 0;
  void* mapped_ = nullptr;
  bool coherent_ = true;
};

// A Buffer of `count` elements of T (T trivially copyable).
template <class T>
class TypedBuffer : public Buffer {
 public:
  TypedBuffer() = default;
  TypedBuffer(Context& ctx, std::size_t count, MemoryUse use = MemoryUse::DeviceLocal)
      : Buffer(ctx, std::max<VkDeviceSize>(count * sizeof(T), sizeof(T)), use), count_(count) {}
  std::size_t count() const { return count_; }
  void upload(std::span<const T> v, std::size_t first = 0) { Buffer::upload(v.data(), v.size_bytes(), first * sizeof(T)); }
  void download(std::span<T> v, std::size_t first = 0) const { Buffer::download(v.data(), v.size_bytes(), first * sizeof(T)); }
  std::vector<T> download() const {
    std::vector<T> v(count_);
    download(std::span<T>(v));
    return v;
  }

 private:
  std::size_t count_ = 0;
};

}  // namespace hewmesh::gpu
