#include <hewmesh/gpu/submit.h>

#include <cstdint>
#include <fmt/format.h>

namespace hewmesh::gpu {

namespace {
constexpr uint32_t kSetsPerPool = 256;
constexpr uint32_t kBuffersPerSet = 12;  // flow_update binds 9 (lavapipe allows far more per stage)
constexpr uint32_t kQueriesPerPool = 256;  // two per timed dispatch
}  // namespace

double Timings::total_seconds() const {
  double s = 0;
  for (const auto& d : dispatches) s += d.seconds;
  return s;
}

double Timings::seconds(std::string_view label) const {
  double s = 0;
  for (const auto& d : dispatches)
    if (d.label == label) s += d.seconds;
  return s;
}

Recorder::Recorder(Context& ctx) : ctx_(ctx) {
  try {
    VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    ai.commandPool = ctx.command_pool();
    ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    ai.commandBufferCount = 1;
    HEWMESH_VK(vkAllocateCommandBuffers(ctx.device(), &ai, &cmd_));
    VkFenceCreateInfo fi{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    HEWMESH_VK(vkCreateFence(ctx.device(), &fi, nullptr, &fence_));
  } catch (...) {
    release();
    throw;
  }
}

Recorder::~Recorder() { release(); }

void Recorder::release() noexcept {
  VkDevice dev = ctx_.device();
  for (auto p : pools_) vkDestroyDescriptorPool(dev, p, nullptr);
  for (auto q : queries_) vkDestroyQueryPool(dev, q, nullptr);
  pools_.clear();
  queries_.clear();
  if (fence_) vkDestroyFence(dev, fence_, nullptr);
  if (cmd_) vkFreeCommandBuffers(dev, ctx_.command_pool(), 1, &cmd_);
  fence_ = VK_NULL_HANDLE;
  cmd_ = VK_NULL_HANDLE;
}

void Recorder::begin() {
  if (recording_) return;
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  HEWMESH_VK(vkBeginCommandBuffer(cmd_, &bi));
  recording_ = true;
}

VkDescriptorSet Recorder::allocate_set(VkDescriptorSetLayout layout) {
  if (pools_.empty() || pool_used_ == kSetsPerPool) {
    VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kSetsPerPool * kBuffersPerSet};
    VkDescriptorPoolCreateInfo pi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    pi.maxSets = kSetsPerPool;
    pi.poolSizeCount = 1;
    pi.pPoolSizes = &size;
    VkDescriptorPool pool;
    HEWMESH_VK(vkCreateDescriptorPool(ctx_.device(), &pi, nullptr, &pool));
    pools_.push_back(pool);
    pool_used_ = 0;
  }
  VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  ai.descriptorPool = pools_.back();
  ai.descriptorSetCount = 1;
  ai.pSetLayouts = &layout;
  VkDescriptorSet set;
  HEWMESH_VK(vkAllocateDescriptorSets(ctx_.device(), &ai, &set));
  ++pool_used_;
  return set;
}

void Recorder::dispatch(const Kernel& k, std::initializer_list<Binding> bindings, const void* push,
                        std::size_t push_bytes, uint32_t gx, uint32_t gy, uint32_t gz, std::string_view label) {
  if (bindings.size() != k.layout().storage_buffers || bindings.size() > kBuffersPerSet)
    fail(ErrorKind::Internal, fmt::format("internal error: kernel {} takes {} buffers, {} bound", k.name(),
                                          k.layout().storage_buffers, bindings.size()));
  if (push_bytes != k.layout().push_constant_bytes)
    fail(ErrorKind::Internal, fmt::format("internal error: kernel {} takes {} push-constant bytes, {} given", k.name(),
                                          k.layout().push_constant_bytes, push_bytes));
  if (gx == 0 || gy == 0 || gz == 0) return;  // nothing to do; an empty dispatch is legal but pointless
  begin();
  VkDescriptorSet set = allocate_set(k.set_layout());
  VkDescriptorBufferInfo infos[kBuffersPerSet];
  VkWriteDescriptorSet writes[kBuffersPerSet];
  uint32_t i = 0;
  const uint64_t max_range = ctx_.info().max_storage_buffer_range;
  for (const Binding& b : bindings) {
    VkDeviceSize range = b.range == VK_WHOLE_SIZE ? b.buffer->size() - b.offset : b.range;
    if (range > max_range)
      fail(ErrorKind::Internal, fmt::format("internal error: kernel {} binding {} covers {} bytes, more than the "
                                            "device's maxStorageBufferRange {}; tile it", k.name(), i, range, max_range));
    infos[i] = {b.buffer->handle(), b.offset, range};
    writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    writes[i].dstSet = set;
    writes[i].dstBinding = i;
    writes[i].descriptorCount = 1;
    writes[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    writes[i].pBufferInfo = &infos[i];
    ++i;
  }
  vkUpdateDescriptorSets(ctx_.device(), i, writes, 0, nullptr);

  bool timed = ctx_.info().timestamps;
  uint32_t q = 0;
  VkQueryPool qp = VK_NULL_HANDLE;
  if (timed) {
    std::size_t n = labels_.size();
    if (n * 2 >= queries_.size() * kQueriesPerPool) {
      VkQueryPoolCreateInfo qi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
      qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
      qi.queryCount = kQueriesPerPool;
      VkQueryPool pool;
      HEWMESH_VK(vkCreateQueryPool(ctx_.device(), &qi, nullptr, &pool));
      queries_.push_back(pool);
      vkCmdResetQueryPool(cmd_, pool, 0, kQueriesPerPool);
    }
    qp = queries_[n * 2 / kQueriesPerPool];
    q = static_cast<uint32_t>(n * 2 % kQueriesPerPool);
    labels_.emplace_back(label.empty() ? k.name() : std::string(label));
    vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, qp, q);
  }
  vkCmdBindPipeline(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, k.pipeline());
  vkCmdBindDescriptorSets(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, k.pipeline_layout(), 0, 1, &set, 0, nullptr);
  if (push_bytes)
    vkCmdPushConstants(cmd_, k.pipeline_layout(), VK_SHADER_STAGE_COMPUTE_BIT, 0, static_cast<uint32_t>(push_bytes), push);
  vkCmdDispatch(cmd_, gx, gy, gz);
  if (timed) vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, qp, q + 1);
}

void Recorder::barrier() {
  begin();
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT |
                     VK_ACCESS_TRANSFER_WRITE_BIT;
  vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &mb, 0, nullptr, 0,
                       nullptr);
}

void Recorder::copy(const Buffer& src, const Buffer& dst, VkDeviceSize bytes, VkDeviceSize src_offset,
                    VkDeviceSize dst_offset) {
  if (bytes == 0) return;
  begin();
  VkBufferCopy region{src_offset, dst_offset, bytes};
  vkCmdCopyBuffer(cmd_, src.handle(), dst.handle(), 1, &region);
}

void Recorder::fill(const Buffer& dst, uint32_t value, VkDeviceSize offset, VkDeviceSize bytes) {
  begin();
  vkCmdFillBuffer(cmd_, dst.handle(), offset, bytes, value);
}

Timings Recorder::submit_and_wait() {
  Timings t;
  if (!recording_) return t;
  HEWMESH_VK(vkEndCommandBuffer(cmd_));
  recording_ = false;
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd_;
  HEWMESH_VK(vkQueueSubmit(ctx_.queue(), 1, &si, fence_));
  HEWMESH_VK(vkWaitForFences(ctx_.device(), 1, &fence_, VK_TRUE, UINT64_MAX));
  HEWMESH_VK(vkResetFences(ctx_.device(), 1, &fence_));
  if (!labels_.empty()) {
    t.available = true;
    const double ns = ctx_.info().timestamp_period_ns;
    for (std::size_t n = 0; n < labels_.size(); ++n) {
      uint64_t ticks[2];
      VkQueryPool qp = queries_[n * 2 / kQueriesPerPool];
      uint32_t q = static_cast<uint32_t>(n * 2 % kQueriesPerPool);
      HEWMESH_VK(vkGetQueryPoolResults(ctx_.device(), qp, q, 2, sizeof(ticks), ticks, sizeof(uint64_t),
                                       VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
      double s = ticks[1] >= ticks[0] ? double(ticks[1] - ticks[0]) * ns * 1e-9 : 0.0;
      t.dispatches.push_back({labels_[n], s});
    }
  }
  labels_.clear();
  for (auto q : queries_) vkDestroyQueryPool(ctx_.device(), q, nullptr);
  queries_.clear();
  for (auto p : pools_) vkResetDescriptorPool(ctx_.device(), p, 0);
  // Keep one pool for reuse; destroy the rest.
  while (pools_.size() > 1) {
    vkDestroyDescriptorPool(ctx_.device(), pools_.back(), nullptr);
    pools_.pop_back();
  }
  pool_used_ = 0;
  HEWMESH_VK(vkResetCommandBuffer(cmd_, 0));
  return t;
}

}  // namespace hewmesh::gpu
