#include <hewmesh/gpu/buffer.h>
#include <hewmesh/gpu/submit.h>

#include <algorithm>
#include <cstring>
#include <fmt/format.h>
#include <utility>

namespace hewmesh::gpu {

namespace {
constexpr VkBufferUsageFlags kUsage =
    VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
constexpr std::size_t kStagingChunk = std::size_t(64) << 20;  // bytes per staged transfer
}  // namespace

Buffer::Buffer(Context& ctx, VkDeviceSize bytes, MemoryUse use) : ctx_(&ctx), size_(bytes) {
  if (bytes == 0) fail(ErrorKind::Internal, "internal error: zero-sized GPU buffer");
  if (ctx.info().max_memory_allocation_size && bytes > ctx.info().max_memory_allocation_size)
    fail(ErrorKind::Device, fmt::format("{}: a {} MiB buffer exceeds the device's largest allocation ({} MiB)",
                                        ctx.info().name, bytes >> 20, ctx.info().max_memory_allocation_size >> 20));
  VkBufferCreateInfo bi{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  bi.size = (bytes + 15) / 16 * 16;  // padded so kernels may read whole vec4s at the end
  bi.usage = kUsage;
  bi.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VkDevice dev = ctx.device();
  HEWMESH_VK(vkCreateBuffer(dev, &bi, nullptr, &buffer_));
  try {
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(dev, buffer_, &req);
    VkMemoryPropertyFlags got = 0;
    uint32_t type = use == MemoryUse::DeviceLocal
                        ? ctx.memory_type(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT,
                                          VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, &got)
                        : ctx.memory_type(req.memoryTypeBits, VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT,
                                          VK_MEMORY_PROPERTY_HOST_COHERENT_BIT | VK_MEMORY_PROPERTY_HOST_CACHED_BIT, &got);
    VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    ai.allocationSize = req.size;
    ai.memoryTypeIndex = type;
    VkResult r = vkAllocateMemory(dev, &ai, nullptr, &memory_);
    if (r == VK_ERROR_OUT_OF_DEVICE_MEMORY || r == VK_ERROR_OUT_OF_HOST_MEMORY)
      fail(ErrorKind::Device, fmt::format("{}: out of memory allocating a {} MiB buffer", ctx.info().name, bytes >> 20));
    HEWMESH_VK(r);
    HEWMESH_VK(vkBindBufferMemory(dev, buffer_, memory_, 0));
    if (got & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) {
      HEWMESH_VK(vkMapMemory(dev, memory_, 0, VK_WHOLE_SIZE, 0, &mapped_));
      coherent_ = got & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    }
  } catch (...) {
    release();
    throw;
  }
}

Buffer::~Buffer() { release(); }

void Buffer::release() noexcept {
  if (!ctx_) return;
  VkDevice dev = ctx_->device();
  if (mapped_) vkUnmapMemory(dev, memory_);
  if (buffer_) vkDestroyBuffer(dev, buffer_, nullptr);
  if (memory_) vkFreeMemory(dev, memory_, nullptr);
  buffer_ = VK_NULL_HANDLE;
  memory_ = VK_NULL_HANDLE;
  mapped_ = nullptr;
}

Buffer::Buffer(Buffer&& o) noexcept
    : ctx_(std::exchange(o.ctx_, nullptr)), buffer_(std::exchange(o.buffer_, VK_NULL_HANDLE)),
      memory_(std::exchange(o.memory_, VK_NULL_HANDLE)), size_(std::exchange(o.size_, 0)),
      mapped_(std::exchange(o.mapped_, nullptr)), coherent_(o.coherent_) {}

Buffer& Buffer::operator=(Buffer&& o) noexcept {
  if (this != &o) {
    release();
    ctx_ = std::exchange(o.ctx_, nullptr);
    buffer_ = std::exchange(o.buffer_, VK_NULL_HANDLE);
    memory_ = std::exchange(o.memory_, VK_NULL_HANDLE);
    size_ = std::exchange(o.size_, 0);
    mapped_ = std::exchange(o.mapped_, nullptr);
    coherent_ = o.coherent_;
  }
  return *this;
}

void Buffer::upload(const void* src, std::size_t bytes, std::size_t offset) {
  if (bytes == 0) return;
  HEWMESH_ASSERT(offset + bytes <= size_, "upload past the end of a GPU buffer");
  if (mapped_) {
    std::memcpy(static_cast<char*>(mapped_) + offset, src, bytes);
    if (!coherent_) {
      VkMappedMemoryRange r{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE, nullptr, memory_, 0, VK_WHOLE_SIZE};
      HEWMESH_VK(vkFlushMappedMemoryRanges(ctx_->device(), 1, &r));
    }
    return;
  }
  staged_copy(const_cast<void*>(src), bytes, offset, true);
}

void Buffer::download(void* dst, std::size_t bytes, std::size_t offset) const {
  if (bytes == 0) return;
  HEWMESH_ASSERT(offset + bytes <= size_, "download past the end of a GPU buffer");
  if (mapped_) {
    if (!coherent_) {
      VkMappedMemoryRange r{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE, nullptr, memory_, 0, VK_WHOLE_SIZE};
      HEWMESH_VK(vkInvalidateMappedMemoryRanges(ctx_->device(), 1, &r));
    }
    std::memcpy(dst, static_cast<const char*>(mapped_) + offset, bytes);
    return;
  }
  staged_copy(dst, bytes, offset, false);
}

void Buffer::staged_copy(void* host, std::size_t bytes, std::size_t offset, bool to_device) const {
  Buffer staging(*ctx_, std::min(bytes, kStagingChunk), MemoryUse::HostVisible);
  Recorder rec(*ctx_);
  for (std::size_t done = 0; done < bytes; done += kStagingChunk) {
    std::size_t n = std::min(kStagingChunk, bytes - done);
    char* h = static_cast<char*>(host) + done;
    if (to_device) {
      staging.upload(h, n);
      rec.copy(staging, *this, n, 0, offset + done);
      rec.submit_and_wait();
    } else {
      rec.copy(*this, staging, n, offset + done, 0);
      rec.submit_and_wait();
      staging.download(h, n);
    }
  }
}

void Buffer::fill_zero() {
  if (mapped_) {
    std::memset(mapped_, 0, size_);
    return;
  }
  Recorder rec(*ctx_);
  rec.fill(*this, 0);
  rec.submit_and_wait();
}

}  // namespace hewmesh::gpu
