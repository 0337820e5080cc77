// The pipeline report: report.json (validated by tools/schema/run_report.schema.json) and report.html
// with the pictures. The JSON object is built up stage by stage by `hewmesh run`.
#pragma once
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace hewmesh::tool {

// crc32 and byte count of a file, for the report's input checksum.
nlohmann::json file_checksum(const std::filesystem::path& file);

// report.html beside report.json: headline numbers, per-stage tables and the pictures listed in
// report["pictures"] (paths relative to the output folder). Written atomically.
void write_report_html(const nlohmann::json& report, const std::filesystem::path& file);

}  // namespace hewmesh::tool
