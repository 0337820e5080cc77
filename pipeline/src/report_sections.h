// Private to the report writer: the sections of report.html, each a piece of HTML from the report's
// model (report_model.h) and, for what only one section shows, the report.json object itself.
#pragma once
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

#include "report_model.h"

namespace hewmesh::pipeline::report {

// The top: the input, the verdict against the bounds, and three cards: what came out (tissues with
// their colours, voxels and volumes; the meshes), how good (each check with its mark), how long (the
// total and the stages' time chart).
std::string summary_section(const Model& m);

// The stages' time chart: one bar per stage from its start, a stage that ran beside others hatched.
std::string stage_time_chart(const Model& m, int width);

// The stages in run order: time, the few numbers that matter, the rest in a details element.
std::string stages_section(const Model& m, const nlohmann::json& report);

// Plots: segmentation energy and changed voxels per iteration; dihedral, Joe–Liu and scaled-Jacobian
// histograms before and after improvement; per-tissue volume deviation of the meshes from the voxels.
std::string plots_section(const Model& m, const nlohmann::json& report);

// report["pictures"], each with its caption and a legend (tissue colours, or the quality colour scale
// with numbers). dir is the report's folder, where a missing picture is said to be missing.
std::string pictures_section(const Model& m, const nlohmann::json& report, const std::filesystem::path& dir);

// A nested table of a JSON object's members (objects as nested tables, scalars and arrays as text by
// html::value), for the details of a stage; never a cell holding JSON text.
std::string details_table(const nlohmann::json& object, int depth = 0);

}  // namespace hewmesh::pipeline::report
