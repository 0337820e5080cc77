// The pipeline report's files: report.json (validated by tools/schema/run_report.schema.json) is the
// JSON object run_pipeline builds up stage by stage; report.html shows it to a person with plots and the
// pictures, and can be rebuilt from report.json alone (rebuild_report_html, `hewmesh report DIR`).
#pragma once
#include <hewmesh/volume.h>

#include <nlohmann/json.hpp>

#include <cstddef>
#include <filesystem>
#include <string>

namespace hewmesh::pipeline {

// crc32 and byte count of a file, for the report's input checksum: {"crc32": "8 hex digits", "bytes": n}.
// Throws Error(Io) when the file cannot be read.
nlohmann::json file_checksum(const std::filesystem::path& file);
// The same of bytes in memory (an image given as an array rather than a file).
nlohmann::json memory_checksum(const void* data, std::size_t bytes);

// The name of class `label` (0-based) of a segmentation into `classes` classes, whose labels run by
// increasing intensity (segment.h): label 0 is "background" (never meshed); with 4 classes, the tissues
// of a brain T1 (the default run's input) by increasing intensity: 1 "CSF", 2 "GM", 3 "WM"; any other
// label "class k" (k = label).
std::string tissue_name(int label, int classes);

// report.json's "tissues": one object per label 0 .. max(classes, max label + 1) − 1, ascending:
//   {"label": l, "name": tissue_name(l, classes), "colour": "#rrggbb" (picture::label_colour, the colour
//    of the label pictures and the material renders), "voxels": n, "volume_ml": n × voxel volume / 1000}.
nlohmann::json tissues_json(const LabelVolume& labels, int classes);

// report.html from a report.json object: at the top the answer (input; each tissue with its colour,
// voxels and volume; tet and hex counts; each quality measure against the pipeline's bounds with a
// pass/short mark; the total time), then the stages in the order they ran with a time chart and their
// numbers (the rest folded away), plots (segmentation energy and changed voxels, quality histograms
// before and after improvement, per-tissue volume deviation) and the pictures of report["pictures"]
// (paths relative to file's folder) with their legends. Self-contained apart from the pictures: inline
// CSS and SVG, nothing fetched. Reports of earlier runs (without "tissues" or totals.stages) are shown
// from what they hold. Written atomically; throws Error(Io).
void write_report_html(const nlohmann::json& report, const std::filesystem::path& file);

// Rebuilds dir/report.html from dir/report.json (and the pictures it lists, which stay where they are).
// Throws Error(Io) when report.json cannot be read or report.html written, Error(InvalidInput) when
// report.json is not a JSON object.
void rebuild_report_html(const std::filesystem::path& dir);

}  // namespace hewmesh::pipeline
