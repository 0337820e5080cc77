// hewmesh info: the Vulkan devices found, the one --device picks and why, and its limits.
#include <hewmesh/gpu/context.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstdio>

#include "commands.h"

namespace hewmesh::tool {

namespace {

nlohmann::json device_json(const gpu::DeviceInfo& d) {
  return {{"name", d.name},
          {"type", d.type},
          {"driver", d.driver},
          {"api_version", gpu::api_version_string(d.api_version)},
          {"subgroup_size", d.subgroup_size},
          {"max_storage_buffer_range", d.max_storage_buffer_range},
          {"max_memory_allocation_size", d.max_memory_allocation_size},
          {"max_compute_shared_memory", d.max_compute_shared_memory},
          {"max_workgroup_invocations", d.max_workgroup_invocations},
          {"shader_float64", d.shader_float64},
          {"shader_int64", d.shader_int64},
          {"timestamps", d.timestamps},
          {"usable", d.score >= 0}};
}

void print_devices(const GlobalOptions& g, bool json) {
  auto choice = gpu::parse_device_choice(g.device);
  gpu::DeviceSurvey s = gpu::survey_devices(choice);
  const bool fallback = s.chosen < 0;
  const char* compute = choice == gpu::DeviceChoice::Cpu ? "cpu-reference"
                        : fallback                      ? (choice == gpu::DeviceChoice::Gpu ? "none" : "cpu-reference")
                                                        : "vulkan";
  if (json) {
    nlohmann::json j;
    j["version"] = HEWMESH_VERSION;
    j["device_choice"] = gpu::to_string(choice);
    j["compute"] = compute;
    j["reason"] = s.reason;
    j["devices"] = nlohmann::json::array();
    for (const auto& d : s.devices) j["devices"].push_back(device_json(d));
    j["chosen"] = fallback ? nlohmann::json() : nlohmann::json(s.devices[static_cast<std::size_t>(s.chosen)].name);
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("hewmesh %s\n", HEWMESH_VERSION);
    std::printf("device choice: %s\n", gpu::to_string(choice));
    if (choice != gpu::DeviceChoice::Cpu) {
      std::printf("vulkan devices: %zu\n", s.devices.size());
      for (std::size_t i = 0; i < s.devices.size(); ++i) {
        const auto& d = s.devices[i];
        std::printf("  [%zu] %s (%s, Vulkan %s%s%s)%s\n", i, d.name.c_str(), d.type.c_str(),
                    gpu::api_version_string(d.api_version).c_str(), d.driver.empty() ? "" : ", ", d.driver.c_str(),
                    static_cast<int>(i) == s.chosen ? "  <- chosen" : "");
      }
    }
    std::printf("chosen: %s\n", s.reason.c_str());
    if (!fallback) {
      const auto& d = s.devices[static_cast<std::size_t>(s.chosen)];
      std::printf("limits: subgroup size %u, maxStorageBufferRange %llu MiB, max allocation %llu MiB, "
                  "shared memory %u KiB, workgroup invocations %u, float64 %s, timestamps %s\n",
                  d.subgroup_size, static_cast<unsigned long long>(d.max_storage_buffer_range >> 20),
                  static_cast<unsigned long long>(d.max_memory_allocation_size >> 20), d.max_compute_shared_memory >> 10,
                  d.max_workgroup_invocations, d.shader_float64 ? "yes" : "no", d.timestamps ? "yes" : "no");
    }
    std::printf("compute path: %s\n", compute);
  }
  if (choice == gpu::DeviceChoice::Auto && fallback && !g.quiet)
    std::fprintf(stderr, "hewmesh: no Vulkan device (%s); using the CPU reference\n", s.reason.c_str());
  if (choice == gpu::DeviceChoice::Gpu && fallback)
    fail(ErrorKind::Device, "--device gpu: no Vulkan device (" + s.reason + "); use --device cpu or auto");
}

}  // namespace

void register_info(CLI::App& app, GlobalOptions& g) {
  auto* cmd = app.add_subcommand("info", "Show the compute devices hewmesh finds and the one it would use");
  auto json = std::make_shared<bool>(false);
  cmd->add_flag("--json", *json, "print JSON");
  cmd->callback([&g, json] { print_devices(g, *json); });
}

}  // namespace hewmesh::tool
