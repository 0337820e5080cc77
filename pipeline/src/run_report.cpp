#include <hewmesh/pipeline/run_report.h>

#include <hewmesh/core/label_volumes.h>
#include <hewmesh/error.h>
#include <hewmesh/picture/slice_overlay.h>

#include <fmt/format.h>
#include <zlib.h>

#include <algorithm>
#include <fstream>
#include <vector>

namespace hewmesh::pipeline {

nlohmann::json file_checksum(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(ErrorKind::Io, file.string() + ": cannot read for its checksum");
  uLong crc = crc32(0L, Z_NULL, 0);
  std::vector<char> buf(1 << 20);
  uint64_t bytes = 0;
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    auto n = in.gcount();
    if (n <= 0) break;
    crc = crc32(crc, reinterpret_cast<const Bytef*>(buf.data()), static_cast<uInt>(n));
    bytes += static_cast<uint64_t>(n);
  }
  return {{"crc32", fmt::format("{:08x}", crc)}, {"bytes", bytes}};
}

nlohmann::json memory_checksum(const void* data, std::size_t bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  const auto* p = static_cast<const Bytef*>(data);
  for (std::size_t done = 0; done < bytes;) {
    const std::size_t n = std::min<std::size_t>(bytes - done, std::size_t(1) << 30);
    crc = crc32(crc, p + done, static_cast<uInt>(n));
    done += n;
  }
  return {{"crc32", fmt::format("{:08x}", crc)}, {"bytes", bytes}};
}

std::string tissue_name(int label, int classes) {
  if (label == 0) return "background";
  static const char* const brain_t1[] = {"background", "CSF", "GM", "WM"};
  if (classes == 4 && label < 4) return brain_t1[label];
  return fmt::format("class {}", label);
}

nlohmann::json tissues_json(const LabelVolume& labels, int classes) {
  const core::LabelVolumes v = core::label_volumes(labels);
  const int n = std::max(classes, static_cast<int>(v.voxels.size()));
  nlohmann::json out = nlohmann::json::array();
  for (int l = 0; l < n; ++l) {
    const auto c = picture::label_colour(static_cast<uint16_t>(l));
    out.push_back({{"label", l},
                   {"name", tissue_name(l, classes)},
                   {"colour", fmt::format("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])},
                   {"voxels", v.count(static_cast<uint32_t>(l))},
                   {"volume_ml", v.volume(static_cast<uint32_t>(l)) / 1000}});
  }
  return out;
}

void rebuild_report_html(const std::filesystem::path& dir) {
  const std::filesystem::path file = dir / "report.json";
  std::ifstream in(file);
  if (!in) fail(ErrorKind::Io, file.string() + ": cannot read (expected the report.json of a hewmesh run)");
  nlohmann::json report;
  try {
    report = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    fail(ErrorKind::InvalidInput, file.string() + ": not valid JSON (" + e.what() + ")");
  }
  if (!report.is_object()) fail(ErrorKind::InvalidInput, file.string() + ": expected a JSON object (a hewmesh run's report)");
  write_report_html(report, dir / "report.html");
}

}  // namespace hewmesh::pipeline
