// Labels from elsewhere: a label volume made by another tool, or tissue probability maps, turned into
// the tissue labels that are meshed, for `hewmesh mesh` and run_pipeline (from Mesh). The engine calls
// (io::read_labels, io::labels_from_probability_maps, core::relabel_tissues) in one place, with the
// report section both write. No algorithms here.
#pragma once
#include <hewmesh/core/relabel_tissues.h>
#include <hewmesh/core/tissue_table.h>
#include <hewmesh/io/volume_io.h>
#include <hewmesh/volume.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace hewmesh::pipeline {

// Where the labels come from: a label volume (labels), or probability maps (prob, as --prob takes them:
// io::parse_probability_spec) with their background threshold.
struct TissueSource {
  std::filesystem::path labels;
  std::string prob;
  double prob_threshold = 0.5;
  core::UnlistedLabels unlisted = core::UnlistedLabels::Error;
  bool given() const { return !labels.empty() || !prob.empty(); }
};

// The tissue labels of `source`: the label volume relabelled by `table` (as it is when the table is
// empty), or the arg-max labels of the maps (their labels from `table`, which an empty table is made up
// for from the maps' names). report (may be null) gets {"labels" or "prob", "prob_threshold",
// "map_voxels", "below_threshold_voxels", "tissue_table", "unlisted", "unlisted_voxels"} as they apply.
// Throws what the readers and core::relabel_tissues throw, and Error(InvalidInput) when both or neither
// of labels and prob are given.
LabelVolume read_tissue_labels(const TissueSource& source, core::TissueTable& table, const io::ReadOptions& read,
                               nlohmann::json* report = nullptr);

// Relabels `labels` (named `what`) by a non-empty table; report as above.
LabelVolume relabel_by_table(const LabelVolume& labels, const core::TissueTable& table, core::UnlistedLabels unlisted,
                             const std::string& what, nlohmann::json* report = nullptr);

// The table of a segmentation into `classes` classes, named as the run report names them
// (run_report.h: tissue_name): 0 background, and with 4 classes 1 CSF, 2 GM, 3 WM; each class its own
// source.
core::TissueTable segmentation_tissue_table(int classes);

// report.json's "tissues" for labels named by a table: as run_report.h's tissues_json (label, name,
// colour of the pictures, voxels, volume_ml) for every tissue of the table and every label present,
// ascending, with "table_colour" ("#rrggbb", when the table has one), "simnibs" (the tag, when known)
// and "sources" (the input labels merged into it).
nlohmann::json tissues_json(const LabelVolume& labels, const core::TissueTable& table);

}  // namespace hewmesh::pipeline
