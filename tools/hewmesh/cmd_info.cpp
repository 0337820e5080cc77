// hewmesh info: the Vulkan devices found, the one --device picks and why, and its limits; or, given a
// FILE, what is in a volume: format, dims, spacing, orientation, type, value statistics and labels.
#include <hewmesh/gpu/context.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/io/volume_summary.h>
#include <hewmesh/pipeline/mpi_world.h>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include <cstdio>

#include "commands.h"
#include "volume_options.h"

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
    j["mpi"] = pipeline::mpi_built_in() ? nlohmann::json(pipeline::mpi_library_version()) : nlohmann::json(false);
    j["device_choice"] = gpu::to_string(choice);
    j["compute"] = compute;
    j["reason"] = s.reason;
    j["devices"] = nlohmann::json::array();
    for (const auto& d : s.devices) j["devices"].push_back(device_json(d));
    j["chosen"] = fallback ? nlohmann::json() : nlohmann::json(s.devices[static_cast<std::size_t>(s.chosen)].name);
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("hewmesh %s\n", HEWMESH_VERSION);
    // Build features: MPI for `mpirun -np N hewmesh segment --stream` (HEWMESH_MPI).
    if (pipeline::mpi_built_in()) std::printf("mpi: built in (%s)\n", pipeline::mpi_library_version().c_str());
    else std::printf("mpi: not built in (HEWMESH_MPI=OFF)\n");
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

nlohmann::json matrix_json(const Eigen::Matrix4d& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) rows.push_back({m(i, 0), m(i, 1), m(i, 2), m(i, 3)});
  return rows;
}

void print_volume(const std::string& file, io::ReadOptions opts, bool json) {
  opts.allow_nonfinite = true;  // counted and reported, not refused
  io::VolumeFileInfo info;
  Volume v = io::read_volume(file, opts, &info);
  const io::VolumeSummary s = io::summarize(v);
  const Grid& g = v.grid;
  const Eigen::Vector3d origin = g.voxel_to_world.block<3, 1>(0, 3);
  if (json) {
    nlohmann::json j;
    j["file"] = file;
    j["format"] = info.format;
    j["data_file"] = info.data_file;
    j["compressed"] = info.compressed;
    j["dims"] = g.dims;
    j["spacing"] = g.spacing;
    j["origin"] = {origin[0], origin[1], origin[2]};
    j["voxel_to_world"] = matrix_json(g.voxel_to_world);
    j["orientation"] = info.orientation;
    j["type"] = to_string(info.type);
    j["endian"] = info.big_endian ? "big" : "little";
    j["volumes"] = info.volumes;
    j["volume_index"] = info.volume_index;
    if (info.format.rfind("nifti", 0) == 0 || info.format == "analyze") {
      j["sform_code"] = info.sform_code;
      j["qform_code"] = info.qform_code;
      j["scl_slope"] = info.scl_slope;
      j["scl_inter"] = info.scl_inter;
    }
    if (info.chunks[0] > 0) {  // chunked store (OME-Zarr / Zarr v2)
      j["chunks"] = info.chunks;
      j["compressor"] = info.compressor;
      j["levels"] = info.levels;
      j["label_images"] = info.label_images;
    }
    j["voxels"] = s.voxels;
    j["nonfinite"] = info.nonfinite;
    j["nonzero"] = s.nonzero;
    j["min"] = s.min;
    j["max"] = s.max;
    j["mean"] = s.mean;
    j["stddev"] = s.stddev;
    j["percentiles"] = {{"p1", s.percentiles[0]}, {"p25", s.percentiles[1]}, {"p50", s.percentiles[2]},
                        {"p75", s.percentiles[3]}, {"p99", s.percentiles[4]}, {"exact", s.percentiles_exact}};
    j["histogram"] = {{"bins", s.histogram.size()}, {"min", s.min}, {"max", s.max}, {"counts", s.histogram}};
    j["integer_valued"] = s.integer_valued;
    if (s.integer_valued) {
      j["distinct_values"] = s.distinct;
      nlohmann::json labels = nlohmann::json::array();
      for (auto [value, count] : s.labels) labels.push_back({{"value", value}, {"count", count}});
      j["labels"] = labels;
    }
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  std::printf("file:        %s\n", file.c_str());
  std::printf("format:      %s%s%s\n", info.format.c_str(), info.compressed ? " (compressed)" : "",
              info.data_file != file ? fmt::format(", data in {}", info.data_file).c_str() : "");
  std::printf("dims:        %lld x %lld x %lld%s\n", static_cast<long long>(g.dims[0]), static_cast<long long>(g.dims[1]),
              static_cast<long long>(g.dims[2]),
              info.volumes > 1 ? fmt::format("  (volume {} of {})", info.volume_index, info.volumes).c_str() : "");
  std::printf("spacing:     %s mm\n", fmt::format("{:.6g} x {:.6g} x {:.6g}", g.spacing[0], g.spacing[1], g.spacing[2]).c_str());
  std::printf("orientation: %s  (voxel axes -> RAS+ world)\n", info.orientation.c_str());
  std::printf("origin:      %s mm\n", fmt::format("({:.6g}, {:.6g}, {:.6g})", origin[0], origin[1], origin[2]).c_str());
  for (int i = 0; i < 3; ++i)
    std::printf("%s %s\n", i == 0 ? "affine:     " : "            ",
                fmt::format("[{:10.6g} {:10.6g} {:10.6g} {:10.6g}]", g.voxel_to_world(i, 0), g.voxel_to_world(i, 1),
                            g.voxel_to_world(i, 2), g.voxel_to_world(i, 3)).c_str());
  if (info.format.rfind("nifti", 0) == 0 || info.format == "analyze")
    std::printf("nifti:       sform_code %d, qform_code %d, scl_slope %g, scl_inter %g\n", info.sform_code,
                info.qform_code, info.scl_slope, info.scl_inter);
  if (info.chunks[0] > 0) {  // chunked store (OME-Zarr / Zarr v2)
    std::printf("chunks:      %lld x %lld x %lld voxels, compressor %s\n", static_cast<long long>(info.chunks[0]),
                static_cast<long long>(info.chunks[1]), static_cast<long long>(info.chunks[2]), info.compressor.c_str());
    std::printf("levels:      %zu:", info.levels.size());
    for (const auto& d : info.levels) std::printf(" %lldx%lldx%lld", static_cast<long long>(d[0]), static_cast<long long>(d[1]), static_cast<long long>(d[2]));
    std::printf("\n");
    if (!info.label_images.empty()) std::printf("label images: %s\n", fmt::format("{}", fmt::join(info.label_images, ", ")).c_str());
  }
  std::printf("type:        %s%s\n", to_string(info.type), size_of(info.type) > 1 ? (info.big_endian ? " big-endian" : " little-endian") : "");
  std::printf("voxels:      %lld (%lld non-zero, %lld NaN/Inf)\n", static_cast<long long>(s.voxels),
              static_cast<long long>(s.nonzero), static_cast<long long>(info.nonfinite));
  std::printf("values:      min %s, max %s, mean %s, sd %s\n", fmt::format("{:.6g}", s.min).c_str(),
              fmt::format("{:.6g}", s.max).c_str(), fmt::format("{:.6g}", s.mean).c_str(),
              fmt::format("{:.6g}", s.stddev).c_str());
  std::printf("percentiles: 1%% %s, 25%% %s, 50%% %s, 75%% %s, 99%% %s%s\n", fmt::format("{:.6g}", s.percentiles[0]).c_str(),
              fmt::format("{:.6g}", s.percentiles[1]).c_str(), fmt::format("{:.6g}", s.percentiles[2]).c_str(),
              fmt::format("{:.6g}", s.percentiles[3]).c_str(), fmt::format("{:.6g}", s.percentiles[4]).c_str(),
              s.percentiles_exact ? "" : " (lower edge of a 1/4096-range bin)");
  std::printf("histogram:   %zu bins over [%s, %s]:", s.histogram.size(), fmt::format("{:.6g}", s.min).c_str(),
              fmt::format("{:.6g}", s.max).c_str());
  for (int64_t c : s.histogram) std::printf(" %lld", static_cast<long long>(c));
  std::printf("\n");
  if (s.integer_valued) {
    std::printf("labels:      %lld distinct values%s\n", static_cast<long long>(s.distinct),
                s.labels.empty() ? " (too many to list)" : "");
    for (auto [value, count] : s.labels)
      std::printf("  %8lld: %lld voxels (%.2f%%)\n", static_cast<long long>(value), static_cast<long long>(count),
                  100.0 * static_cast<double>(count) / static_cast<double>(std::max<int64_t>(1, s.voxels)));
  }
}

struct InfoArgs {
  bool json = false;
  std::string file;
  io::ReadOptions read;
};

}  // namespace

void register_info(CLI::App& app, GlobalOptions& g) {
  auto* cmd = app.add_subcommand(
      "info", "Show what is in a volume FILE (format, dims, spacing, orientation, type, values, labels); without FILE, "
              "the compute devices hewmesh finds and the one it would use");
  auto a = std::make_shared<InfoArgs>();
  cmd->add_flag("--json", a->json, "print JSON");
  cmd->add_option("FILE", a->file, "a volume: .nii, .nii.gz, .hdr/.img, .nrrd, .nhdr, .mha, .mhd, .zarr, or raw with --dims/--type");
  add_read_options(cmd, a->read);
  cmd->callback([&g, a] {
    if (a->file.empty())
      print_devices(g, a->json);
    else
      print_volume(a->file, a->read, a->json);
  });
}

}  // namespace hewmesh::tool
