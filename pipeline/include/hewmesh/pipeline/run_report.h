// The pipeline report's files: report.json (validated by tools/schema/run_report.schema.json) is the
// JSON object run_pipeline builds up stage by stage; report.html shows it with the pictures.
#pragma once
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace hewmesh::pipeline {

// crc32 and byte count of a file, for the report's input checksum: {"crc32": "8 hex digits", "bytes": n}.
// Throws Error(Io) when the file cannot be read.
nlohmann::json file_checksum(const std::filesystem::path& file);

// report.html beside report.json: headline numbers, per-stage tables and the pictures listed in
// report["pictures"] (paths relative to the output folder). Written atomically; throws Error(Io).
void write_report_html(const nlohmann::json& report, const std::filesystem::path& file);

}  // namespace hewmesh::pipeline
