#include <hewmesh/gpu/context.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fmt/format.h>
#if defined(__SANITIZE_ADDRESS__)
#include <dlfcn.h>
#include <link.h>
#include <string>
#include <vector>
#endif

namespace hewmesh::gpu {

namespace {
// Sanitised builds only. LeakSanitizer decides reachability at exit, after the Vulkan loader has unloaded
// the driver in vkDestroyInstance; memory a driver keeps in its globals until exit (lavapipe keeps two
// 56-byte blocks once it has rendered) then looks leaked, from an "<unknown module>" no suppression can name.
// Pinning the loaded drivers (RTLD_NODELETE) keeps their globals mapped, so LSan sees that memory as
// reachable and still checks everything else (docs/benchmarks/sanitizers.md has the experiment).
void pin_vulkan_drivers_for_leak_check() noexcept {
#if defined(__SANITIZE_ADDRESS__)
  std::vector<std::string> drivers;
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void* out) -> int {
        const char* n = info->dlpi_name;
        if (n && std::strstr(n, "/libvulkan_")) static_cast<std::vector<std::string>*>(out)->emplace_back(n);
        return 0;
      },
      &drivers);
  for (const auto& d : drivers) (void)dlopen(d.c_str(), RTLD_LAZY | RTLD_NOLOAD | RTLD_NODELETE);
#endif
}
}  // namespace

DeviceChoice parse_device_choice(std::string_view s) {
  if (s == "auto") return DeviceChoice::Auto;
  if (s == "gpu") return DeviceChoice::Gpu;
  if (s == "cpu") return DeviceChoice::Cpu;
  fail(ErrorKind::InvalidInput, fmt::format("--device '{}': expected auto, gpu or cpu", s));
}

const char* to_string(DeviceChoice c) noexcept {
  switch (c) {
    case DeviceChoice::Auto: return "auto";
    case DeviceChoice::Gpu: return "gpu";
    case DeviceChoice::Cpu: return "cpu";
  }
  return "?";
}

const char* to_string(VkResult r) noexcept {
  switch (r) {
#define HEWMESH_CASE(x) case x: return #x;
    HEWMESH_CASE(VK_SUCCESS) HEWMESH_CASE(VK_NOT_READY) HEWMESH_CASE(VK_TIMEOUT) HEWMESH_CASE(VK_INCOMPLETE)
    HEWMESH_CASE(VK_ERROR_OUT_OF_HOST_MEMORY) HEWMESH_CASE(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    HEWMESH_CASE(VK_ERROR_INITIALIZATION_FAILED) HEWMESH_CASE(VK_ERROR_DEVICE_LOST)
    HEWMESH_CASE(VK_ERROR_MEMORY_MAP_FAILED) HEWMESH_CASE(VK_ERROR_LAYER_NOT_PRESENT)
    HEWMESH_CASE(VK_ERROR_EXTENSION_NOT_PRESENT) HEWMESH_CASE(VK_ERROR_FEATURE_NOT_PRESENT)
    HEWMESH_CASE(VK_ERROR_INCOMPATIBLE_DRIVER) HEWMESH_CASE(VK_ERROR_TOO_MANY_OBJECTS)
    HEWMESH_CASE(VK_ERROR_FORMAT_NOT_SUPPORTED) HEWMESH_CASE(VK_ERROR_FRAGMENTED_POOL)
    HEWMESH_CASE(VK_ERROR_OUT_OF_POOL_MEMORY) HEWMESH_CASE(VK_ERROR_UNKNOWN)
#undef HEWMESH_CASE
    default: return "VkResult(other)";
  }
}

VulkanError::VulkanError(VkResult r, const char* call, const char* file, int line)
    : Error(ErrorKind::Device, fmt::format("Vulkan call failed with {} ({}) at {}:{}", to_string(r), call, file, line)),
      result_(r) {}

std::string api_version_string(uint32_t v) {
  return fmt::format("{}.{}.{}", VK_API_VERSION_MAJOR(v), VK_API_VERSION_MINOR(v), VK_API_VERSION_PATCH(v));
}

namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

bool env_flag(const char* name) {
  const char* v = std::getenv(name);
  return v && *v && std::strcmp(v, "0") != 0;
}

bool layer_available(const char* name) {
  uint32_t n = 0;
  if (vkEnumerateInstanceLayerProperties(&n, nullptr) != VK_SUCCESS) return false;
  std::vector<VkLayerProperties> layers(n);
  vkEnumerateInstanceLayerProperties(&n, layers.data());
  return std::any_of(layers.begin(), layers.end(), [&](const auto& l) { return std::strcmp(l.layerName, name) == 0; });
}

VkResult create_instance(bool validation, VkInstance* out, const std::vector<std::string>& extra_exts = {}) {
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "hewmesh";
  app.applicationVersion = VK_MAKE_API_VERSION(0, 0, 1, 0);
  app.pEngineName = "hewmesh";
  app.apiVersion = VK_API_VERSION_1_2;
  const char* layers[] = {kValidationLayer};
  std::vector<const char*> exts;
  for (const auto& e : extra_exts) exts.push_back(e.c_str());
  if (validation) exts.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  VkInstanceCreateInfo ci{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ci.pApplicationInfo = &app;
  if (validation) {
    ci.enabledLayerCount = 1;
    ci.ppEnabledLayerNames = layers;
  }
  ci.enabledExtensionCount = static_cast<uint32_t>(exts.size());
  ci.ppEnabledExtensionNames = exts.empty() ? nullptr : exts.data();
  return vkCreateInstance(&ci, nullptr, out);
}

bool instance_extension_available(const std::string& name) {
  uint32_t n = 0;
  if (vkEnumerateInstanceExtensionProperties(nullptr, &n, nullptr) != VK_SUCCESS) return false;
  std::vector<VkExtensionProperties> exts(n);
  vkEnumerateInstanceExtensionProperties(nullptr, &n, exts.data());
  return std::any_of(exts.begin(), exts.end(), [&](const auto& e) { return name == e.extensionName; });
}

bool device_extension_available(VkPhysicalDevice pd, const std::string& name) {
  uint32_t n = 0;
  if (vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, nullptr) != VK_SUCCESS) return false;
  std::vector<VkExtensionProperties> exts(n);
  vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, exts.data());
  return std::any_of(exts.begin(), exts.end(), [&](const auto& e) { return name == e.extensionName; });
}

const char* type_name(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete-gpu";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated-gpu";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual-gpu";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "cpu";
    default: return "other";
  }
}

int type_score(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 400;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 300;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 200;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 100;
    default: return 50;
  }
}

DeviceInfo describe(VkPhysicalDevice pd) {
  DeviceInfo d;
  VkPhysicalDeviceProperties base{};
  vkGetPhysicalDeviceProperties(pd, &base);
  VkPhysicalDeviceSubgroupProperties sub{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES};
  VkPhysicalDeviceDriverProperties drv{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
  VkPhysicalDeviceProperties2 p2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
  p2.pNext = &sub;
  if (base.apiVersion >= VK_API_VERSION_1_2) sub.pNext = &drv;
  vkGetPhysicalDeviceProperties2(pd, &p2);
  const auto& p = p2.properties;
  const auto& lim = p.limits;
  d.name = p.deviceName;
  d.type = type_name(p.deviceType);
  d.driver = base.apiVersion >= VK_API_VERSION_1_2 ? fmt::format("{} {}", drv.driverName, drv.driverInfo) : "";
  d.api_version = p.apiVersion;
  d.vendor_id = p.vendorID;
  d.device_id = p.deviceID;
  d.subgroup_size = sub.subgroupSize;
  d.max_storage_buffer_range = lim.maxStorageBufferRange;
  d.min_storage_buffer_offset_alignment = lim.minStorageBufferOffsetAlignment;
  d.max_compute_shared_memory = lim.maxComputeSharedMemorySize;
  d.max_workgroup_invocations = lim.maxComputeWorkGroupInvocations;
  d.max_workgroup_count_x = lim.maxComputeWorkGroupCount[0];
  d.timestamp_period_ns = lim.timestampPeriod;
  VkPhysicalDeviceMaintenance3Properties m3{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES};
  VkPhysicalDeviceProperties2 p3{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
  p3.pNext = &m3;
  vkGetPhysicalDeviceProperties2(pd, &p3);
  d.max_memory_allocation_size = m3.maxMemoryAllocationSize;
  VkPhysicalDeviceFeatures f{};
  vkGetPhysicalDeviceFeatures(pd, &f);
  d.shader_float64 = f.shaderFloat64;
  d.shader_int64 = f.shaderInt64;
  uint32_t nq = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &nq, nullptr);
  std::vector<VkQueueFamilyProperties> qs(nq);
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &nq, qs.data());
  // Prefer a compute-only family (async compute on GPUs), else any family with compute.
  for (int pass = 0; pass < 2 && d.compute_queue_family == UINT32_MAX; ++pass)
    for (uint32_t i = 0; i < nq; ++i) {
      bool compute = qs[i].queueFlags & VK_QUEUE_COMPUTE_BIT;
      bool graphics = qs[i].queueFlags & VK_QUEUE_GRAPHICS_BIT;
      if (compute && (pass == 1 || !graphics)) {
        d.compute_queue_family = i;
        d.timestamps = qs[i].timestampValidBits > 0 && lim.timestampPeriod > 0;
        break;
      }
    }
  for (uint32_t i = 0; i < nq; ++i)
    if ((qs[i].queueFlags & VK_QUEUE_GRAPHICS_BIT) && (qs[i].queueFlags & VK_QUEUE_COMPUTE_BIT)) {
      d.graphics_queue_family = i;
      break;
    }
  d.score = d.compute_queue_family == UINT32_MAX || p.apiVersion < VK_API_VERSION_1_1 ? -1 : type_score(p.deviceType);
  return d;
}

std::vector<VkPhysicalDevice> physical_devices(VkInstance inst) {
  uint32_t n = 0;
  HEWMESH_VK(vkEnumeratePhysicalDevices(inst, &n, nullptr));
  std::vector<VkPhysicalDevice> pds(n);
  if (n) HEWMESH_VK(vkEnumeratePhysicalDevices(inst, &n, pds.data()));
  return pds;
}

// Index of the best usable device, or -1. Ties keep enumeration order.
int pick(const std::vector<DeviceInfo>& devices) {
  int best = -1;
  for (int i = 0; i < static_cast<int>(devices.size()); ++i)
    if (devices[i].score >= 0 && (best < 0 || devices[i].score > devices[best].score)) best = i;
  return best;
}

std::string pick_reason(const std::vector<DeviceInfo>& devices, int chosen) {
  if (devices.empty()) return "the Vulkan loader reports no physical device";
  if (chosen < 0) return "no device offers a Vulkan 1.1 compute queue";
  const auto& d = devices[chosen];
  std::string why = d.type == "discrete-gpu"     ? "a discrete GPU is preferred"
                    : d.type == "integrated-gpu" ? "no discrete GPU; an integrated GPU is next"
                    : d.type == "virtual-gpu"    ? "no physical GPU; a virtual GPU is next"
                    : d.type == "cpu"            ? "no GPU found; using the CPU Vulkan implementation"
                                                 : "the only usable device";
  return fmt::format("{} ({} of {} devices): {}", d.name, chosen + 1, devices.size(), why);
}

}  // namespace

DeviceSurvey survey_devices(DeviceChoice choice) {
  DeviceSurvey s;
  if (choice == DeviceChoice::Cpu) {
    s.reason = "--device cpu: the CPU reference is used and Vulkan is not touched";
    return s;
  }
  VkInstance inst = VK_NULL_HANDLE;
  VkResult r = create_instance(false, &inst);
  if (r != VK_SUCCESS) {
    s.loader_error = fmt::format("no Vulkan driver could be loaded ({})", to_string(r));
    s.reason = s.loader_error;
    return s;
  }
  s.loader_ok = true;
  try {
    for (auto pd : physical_devices(inst)) s.devices.push_back(describe(pd));
  } catch (const VulkanError& e) {
    s.loader_error = e.what();
  }
  pin_vulkan_drivers_for_leak_check();
  vkDestroyInstance(inst, nullptr);
  s.chosen = pick(s.devices);
  s.reason = s.loader_error.empty() ? pick_reason(s.devices, s.chosen) : s.loader_error;
  return s;
}

Context::Context(const ContextOptions& options) {
  if (options.choice == DeviceChoice::Cpu)
    fail(ErrorKind::Device, "a Vulkan context was requested with --device cpu");
  bool validation = options.validation || env_flag("HEWMESH_VALIDATION");
  if (validation && !layer_available(kValidationLayer))
    fail(ErrorKind::Device, "Vulkan validation was requested but VK_LAYER_KHRONOS_validation is not installed "
                            "(Debian package vulkan-validationlayers)");
  for (const auto& e : options.instance_extensions)
    if (!instance_extension_available(e))
      fail(ErrorKind::Device, fmt::format("the Vulkan instance lacks extension {}", e));
  VkResult r = create_instance(validation, &instance_, options.instance_extensions);
  if (r != VK_SUCCESS)
    fail(ErrorKind::Device, fmt::format("no Vulkan device: the loader found no driver ({})", to_string(r)));
  try {
    if (validation) {
      VkDebugUtilsMessengerCreateInfoEXT mi{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
      mi.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
      mi.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                       VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
      mi.pfnUserCallback = &Context::on_message;
      mi.pUserData = this;
      auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
          vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
      if (!create) fail(ErrorKind::Device, "VK_EXT_debug_utils is not available with the validation layer");
      HEWMESH_VK(create(instance_, &mi, nullptr, &messenger_));
    }
    auto pds = physical_devices(instance_);
    std::vector<DeviceInfo> infos;
    for (auto pd : pds) infos.push_back(describe(pd));
    if (options.graphics)  // a device that cannot draw, or lacks an extension, is unusable here
      for (std::size_t i = 0; i < pds.size(); ++i) {
        bool exts = std::all_of(options.device_extensions.begin(), options.device_extensions.end(),
                                [&](const std::string& e) { return device_extension_available(pds[i], e); });
        if (infos[i].graphics_queue_family == UINT32_MAX || !exts) infos[i].score = -1;
      }
    int chosen = pick(infos);
    reason_ = pick_reason(infos, chosen);
    if (chosen < 0 && options.graphics && !infos.empty())
      reason_ = "no device offers a graphics queue with the extensions the viewer needs";
    if (chosen < 0) fail(ErrorKind::Device, "no Vulkan device: " + reason_);
    physical_ = pds[static_cast<std::size_t>(chosen)];
    info_ = infos[static_cast<std::size_t>(chosen)];
    queue_family_ = options.graphics ? info_.graphics_queue_family : info_.compute_queue_family;
    vkGetPhysicalDeviceMemoryProperties(physical_, &memory_);

    float priority = 1.0f;
    VkDeviceQueueCreateInfo qi{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    qi.queueFamilyIndex = queue_family_;
    qi.queueCount = 1;
    qi.pQueuePriorities = &priority;
    VkPhysicalDeviceFeatures features{};
    features.shaderFloat64 = info_.shader_float64;
    features.shaderInt64 = info_.shader_int64;
    VkDeviceCreateInfo di{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
    di.queueCreateInfoCount = 1;
    di.pQueueCreateInfos = &qi;
    di.pEnabledFeatures = &features;
    std::vector<const char*> dev_exts;
    for (const auto& e : options.device_extensions) dev_exts.push_back(e.c_str());
    di.enabledExtensionCount = static_cast<uint32_t>(dev_exts.size());
    di.ppEnabledExtensionNames = dev_exts.empty() ? nullptr : dev_exts.data();
    HEWMESH_VK(vkCreateDevice(physical_, &di, nullptr, &device_));
    vkGetDeviceQueue(device_, queue_family_, 0, &queue_);
    VkCommandPoolCreateInfo pi{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    pi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pi.queueFamilyIndex = queue_family_;
    HEWMESH_VK(vkCreateCommandPool(device_, &pi, nullptr, &pool_));
  } catch (...) {
    release();
    throw;
  }
}

Context::~Context() { release(); }

void Context::release() noexcept {
  if (device_) {
    vkDeviceWaitIdle(device_);
    if (pool_) vkDestroyCommandPool(device_, pool_, nullptr);
    vkDestroyDevice(device_, nullptr);
  }
  if (messenger_) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(instance_, messenger_, nullptr);
  }
  if (instance_) {
    pin_vulkan_drivers_for_leak_check();
    vkDestroyInstance(instance_, nullptr);
  }
  pool_ = VK_NULL_HANDLE;
  device_ = VK_NULL_HANDLE;
  messenger_ = VK_NULL_HANDLE;
  instance_ = VK_NULL_HANDLE;
}

VkBool32 Context::on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity, VkDebugUtilsMessageTypeFlagsEXT,
                             const VkDebugUtilsMessengerCallbackDataEXT* data, void* self) {
  auto* ctx = static_cast<Context*>(self);
  std::lock_guard<std::mutex> lock(ctx->messages_mutex_);
  const char* level = severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT ? "error" : "warning";
  ctx->messages_.push_back(fmt::format("validation {}: {}", level, data && data->pMessage ? data->pMessage : "?"));
  return VK_FALSE;
}

std::size_t Context::validation_message_count() const {
  std::lock_guard<std::mutex> lock(messages_mutex_);
  return messages_.size();
}

std::vector<std::string> Context::validation_messages() const {
  std::lock_guard<std::mutex> lock(messages_mutex_);
  return messages_;
}

uint32_t Context::memory_type(uint32_t type_bits, VkMemoryPropertyFlags required, VkMemoryPropertyFlags preferred,
                              VkMemoryPropertyFlags* got) const {
  int fallback = -1;
  for (uint32_t i = 0; i < memory_.memoryTypeCount; ++i) {
    if (!(type_bits & (1u << i))) continue;
    auto flags = memory_.memoryTypes[i].propertyFlags;
    if ((flags & required) != required) continue;
    if ((flags & preferred) == preferred) {
      if (got) *got = flags;
      return i;
    }
    if (fallback < 0) fallback = static_cast<int>(i);
  }
  if (fallback < 0) fail(ErrorKind::Device, fmt::format("{}: no memory type with flags {:#x}", info_.name, required));
  if (got) *got = memory_.memoryTypes[fallback].propertyFlags;
  return static_cast<uint32_t>(fallback);
}

uint64_t Context::max_binding_bytes() const {
  uint64_t range = std::min<uint64_t>(info_.max_storage_buffer_range, uint64_t(1) << 31);
  uint64_t align = std::max<uint64_t>(info_.min_storage_buffer_offset_alignment, 16);
  return range / align * align;
}

std::unique_ptr<Context> open_compute(DeviceChoice choice, std::string* notice, bool validation) {
  if (choice == DeviceChoice::Cpu) return nullptr;
  if (choice == DeviceChoice::Auto) {
    DeviceSurvey s = survey_devices(choice);
    if (s.chosen < 0) {
      if (notice) *notice = "hewmesh: no Vulkan device (" + s.reason + "); using the CPU reference";
      return nullptr;
    }
  }
  try {
    return std::make_unique<Context>(ContextOptions{choice, validation});
  } catch (const Error& e) {
    if (choice == DeviceChoice::Gpu)
      fail(ErrorKind::Device, std::string("--device gpu: ") + e.what() + "; use --device cpu or auto");
    throw;
  }
}

}  // namespace hewmesh::gpu
