// Vulkan compute context: instance, physical-device choice, one compute queue, optional validation.
//
// Device choice (--device, env HEWMESH_DEVICE):
//   auto  prefer a discrete GPU, then an integrated GPU, then a virtual GPU, then a CPU implementation
//         (Mesa lavapipe); if no Vulkan device exists the caller falls back to the engine's CPU reference.
//   gpu   a Vulkan device is required (lavapipe counts); none is an error.
//   cpu   never touches Vulkan.
// Validation (VK_LAYER_KHRONOS_validation) is on when ContextOptions::validation is set or env
// HEWMESH_VALIDATION=1; every message the layer emits is counted and kept, so tests can fail on any.
#pragma once
#include <vulkan/vulkan.h>

#include <hewmesh/error.h>

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace hewmesh::gpu {

enum class DeviceChoice { Auto, Gpu, Cpu };
DeviceChoice parse_device_choice(std::string_view s);  // throws Error(InvalidInput)
const char* to_string(DeviceChoice c) noexcept;

// An Error of kind Device that carries the failing VkResult, the call and where it was made.
class VulkanError : public Error {
 public:
  VulkanError(VkResult r, const char* call, const char* file, int line);
  VkResult result() const noexcept { return result_; }

 private:
  VkResult result_;
};
const char* to_string(VkResult r) noexcept;

#define HEWMESH_VK(call)                                                             \
  do {                                                                               \
    VkResult hewmesh_vk_result_ = (call);                                            \
    if (hewmesh_vk_result_ != VK_SUCCESS)                                            \
      throw ::hewmesh::gpu::VulkanError(hewmesh_vk_result_, #call, __FILE__, __LINE__); \
  } while (0)

// What a physical device offers that hewmesh's kernels care about.
struct DeviceInfo {
  std::string name;
  std::string type;  // discrete-gpu | integrated-gpu | virtual-gpu | cpu | other
  std::string driver;
  uint32_t api_version = 0;
  uint32_t vendor_id = 0;
  uint32_t device_id = 0;
  uint32_t subgroup_size = 0;
  uint64_t max_storage_buffer_range = 0;
  uint64_t min_storage_buffer_offset_alignment = 0;
  uint64_t max_memory_allocation_size = 0;
  uint32_t max_compute_shared_memory = 0;
  uint32_t max_workgroup_invocations = 0;
  uint32_t max_workgroup_count_x = 0;
  bool shader_float64 = false;
  bool shader_int64 = false;
  bool timestamps = false;          // compute queue has valid timestamp bits
  double timestamp_period_ns = 0;   // nanoseconds per timestamp tick
  uint32_t compute_queue_family = UINT32_MAX;
  uint32_t graphics_queue_family = UINT32_MAX;  // a family with graphics and compute, if any
  int score = -1;                   // preference under `auto`; < 0: unusable (no compute queue)
};
std::string api_version_string(uint32_t v);

// The devices the Vulkan loader sees, and which one a choice picks and why.
struct DeviceSurvey {
  bool loader_ok = false;         // an instance could be created
  std::string loader_error;       // why not, when !loader_ok
  std::vector<DeviceInfo> devices;
  int chosen = -1;                // index into devices, or -1
  std::string reason;             // one line: why this device (or why none)
};
DeviceSurvey survey_devices(DeviceChoice choice);

struct ContextOptions {
  DeviceChoice choice = DeviceChoice::Auto;
  bool validation = false;  // also on with env HEWMESH_VALIDATION=1
  // For the viewer: the one queue is a graphics+compute family (a device without one is unusable), and
  // these instance/device extensions are enabled (e.g. GLFW's surface extensions, VK_KHR_swapchain);
  // a missing one is an Error(Device) naming it. Off: the compute queue as before.
  bool graphics = false;
  std::vector<std::string> instance_extensions;
  std::vector<std::string> device_extensions;
};

class Context {
 public:
  // Throws Error(Device) when no usable device exists (choice Cpu is an error here too).
  explicit Context(const ContextOptions& options = {});
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  VkInstance instance() const { return instance_; }
  VkPhysicalDevice physical_device() const { return physical_; }
  VkDevice device() const { return device_; }
  VkQueue queue() const { return queue_; }
  uint32_t queue_family() const { return queue_family_; }  // compute family, or graphics with options.graphics
  VkCommandPool command_pool() const { return pool_; }
  const DeviceInfo& info() const { return info_; }
  const std::string& choice_reason() const { return reason_; }
  bool validation_enabled() const { return messenger_ != VK_NULL_HANDLE; }

  // Memory type with all `required` flags, preferring one that also has `preferred`.
  uint32_t memory_type(uint32_t type_bits, VkMemoryPropertyFlags required, VkMemoryPropertyFlags preferred,
                       VkMemoryPropertyFlags* got = nullptr) const;
  // Largest byte range one storage-buffer binding may cover, aligned for binding offsets.
  uint64_t max_binding_bytes() const;

  std::size_t validation_message_count() const;
  std::vector<std::string> validation_messages() const;

 private:
  void release() noexcept;
  static VKAPI_ATTR VkBool32 VKAPI_CALL on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                    VkDebugUtilsMessageTypeFlagsEXT types,
                                                    const VkDebugUtilsMessengerCallbackDataEXT* data, void* self);
  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkPhysicalDeviceMemoryProperties memory_{};
  uint32_t queue_family_ = UINT32_MAX;
  DeviceInfo info_;
  std::string reason_;
  mutable std::mutex messages_mutex_;
  std::vector<std::string> messages_;
};

// For tools: open a context for `choice`, or return null for the CPU path. Under Auto with no Vulkan
// device, returns null and sets *notice to a one-line explanation; under Gpu with none, throws.
std::unique_ptr<Context> open_compute(DeviceChoice choice, std::string* notice, bool validation = false);

}  // namespace hewmesh::gpu
