#include <hewmesh/pipeline/tissue_labels.h>

#include <hewmesh/core/label_volumes.h>
#include <hewmesh/error.h>
#include <hewmesh/io/probability_maps.h>
#include <hewmesh/picture/slice_overlay.h>
#include <hewmesh/pipeline/run_report.h>

#include <fmt/format.h>

#include <set>

namespace hewmesh::pipeline {

LabelVolume relabel_by_table(const LabelVolume& labels, const core::TissueTable& table, core::UnlistedLabels unlisted,
                             const std::string& what, nlohmann::json* report) {
  core::RelabelReport r;
  LabelVolume out = core::relabel_tissues(labels, table, unlisted, what, &r);
  if (report) {
    (*report)["tissue_table"] = table.source;
    (*report)["unlisted"] = r.unlisted;
    (*report)["unlisted_voxels"] = r.unlisted_voxels;
    (*report)["unlisted_as"] = to_string(unlisted);
  }
  return out;
}

LabelVolume read_tissue_labels(const TissueSource& source, core::TissueTable& table, const io::ReadOptions& read,
                               nlohmann::json* report) {
  if (source.labels.empty() == source.prob.empty())
    fail(ErrorKind::InvalidInput, "expected either a label volume or --prob maps, not both or neither");
  nlohmann::json local = nlohmann::json::object();
  nlohmann::json& j = report ? *report : local;
  if (!source.labels.empty()) {
    j["labels"] = source.labels.string();
    const LabelVolume labels = io::read_labels(source.labels, read);
    if (table.empty()) return labels;
    return relabel_by_table(labels, table, source.unlisted, source.labels.string(), &j);
  }
  const auto maps = io::resolve_probability_maps(io::parse_probability_spec(source.prob), table, read);
  io::ProbabilityLabelsReport r;
  LabelVolume labels = io::labels_from_probability_maps(maps, source.prob_threshold, read, &r);
  j["prob"] = source.prob;
  j["prob_threshold"] = source.prob_threshold;
  j["map_voxels"] = r.voxels;
  j["below_threshold_voxels"] = r.background;
  j["tissue_table"] = table.source;
  return labels;
}

core::TissueTable segmentation_tissue_table(int classes) {
  core::TissueTable t;
  t.source = fmt::format("the {} segmentation classes", classes);
  for (int l = 0; l < classes; ++l) {
    core::Tissue x;
    x.label = static_cast<uint16_t>(l);
    x.name = tissue_name(l, classes);
    x.sources = {x.label};
    t.tissues.push_back(std::move(x));
  }
  core::finish_tissue_table(t);
  return t;
}

nlohmann::json tissues_json(const LabelVolume& labels, const core::TissueTable& table) {
  const core::LabelVolumes v = core::label_volumes(labels);
  std::set<uint16_t> present;
  for (const auto& t : table.tissues) present.insert(t.label);
  for (std::size_t l = 0; l < v.voxels.size(); ++l)
    if (v.voxels[l] > 0) present.insert(static_cast<uint16_t>(l));
  nlohmann::json out = nlohmann::json::array();
  for (uint16_t l : present) {
    const auto c = picture::label_colour(l);
    nlohmann::json t = {{"label", l},
                        {"name", table.name(l)},
                        {"colour", fmt::format("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])},
                        {"voxels", v.count(l)},
                        {"volume_ml", v.volume(l) / 1000}};
    if (const core::Tissue* x = table.find(l)) {
      if (x->colour) t["table_colour"] = fmt::format("#{:02x}{:02x}{:02x}", (*x->colour)[0], (*x->colour)[1], (*x->colour)[2]);
      t["sources"] = x->sources;
    }
    if (const auto tag = table.simnibs_tag(l)) t["simnibs"] = *tag;
    out.push_back(std::move(t));
  }
  return out;
}

}  // namespace hewmesh::pipeline
