#include <hewmesh/core/label_volumes.h>
#include <hewmesh/picture/slice_overlay.h>
#include <hewmesh/pipeline/head_report.h>
#include <hewmesh/segment/head_tissues.h>

#include <fmt/format.h>

#include <string>

namespace hewmesh::pipeline {

namespace {

using json = nlohmann::json;

std::string material_name(uint32_t m) {
  if (m == core::kMeshOutside) return "outside";
  const char* n = m <= 0xffff ? segment::head_tissue_name(static_cast<uint16_t>(m)) : nullptr;
  return n ? n : std::to_string(m);
}

json t1_json(const segment::HeadT1Report& t) {
  return {{"coarse_centroids", t.coarse_centroids},
          {"coarse_iterations", t.coarse_iterations},
          {"classes", {{"dark", t.dark_class}, {"gm", t.gm_class}, {"wm", t.wm_class}}},
          {"head_voxels", t.head_voxels},
          {"brain_voxels", t.brain_voxels},
          {"icv_voxels", t.icv_voxels},
          {"brain_centroids", t.brain_centroids},
          {"brain_iterations", t.brain_iterations},
          {"seconds", {{"coarse", t.coarse_seconds}, {"brain", t.brain_seconds}, {"rules", t.rules_seconds}}}};
}

json ct_json(const segment::HeadCtReport& c) {
  return {{"head_voxels", c.head_voxels},
          {"detached_voxels", c.detached_voxels},
          {"bone_voxels", c.bone_voxels},
          {"air_voxels", c.air_voxels},
          {"icv_voxels", c.icv_voxels},
          {"brain_centroids_hu", c.brain_centroids},
          {"brain_iterations", c.brain_iterations},
          {"rind_to_csf_voxels", c.rind_to_csf},
          {"rind_to_gm_voxels", c.rind_to_gm},
          {"seconds", {{"brain", c.brain_seconds}, {"rules", c.rules_seconds}}}};
}

json eyes_json(const segment::HeadEyeReport& e) {
  json eyes = json::array();
  for (std::size_t k = 0; k < e.volume_ml.size(); ++k)
    eyes.push_back({{"volume_ml", e.volume_ml[k]}, {"roundness", e.roundness[k]}, {"centre_mm", e.centre_mm[k]}});
  return {{"found", e.volume_ml.size()}, {"candidates", e.candidates}, {"eye_sized", e.eye_sized}, {"eyes", eyes}, {"seconds", e.seconds}};
}

}  // namespace

json contacts_json(const std::vector<core::MaterialContact>& contacts) {
  json out = json::array();
  for (const auto& c : contacts)
    out.push_back({{"a", material_name(c.a)}, {"b", material_name(c.b)}, {"labels", {c.a, c.b}}, {"count", c.count}});
  return out;
}

json topology_json(const segment::HeadTopologyReport& r) {
  return {{"forbidden_before", contacts_json(r.forbidden_before)},
          {"forbidden_after", contacts_json(r.forbidden_after)},
          {"brain_to_csf", r.brain_to_csf},
          {"closed_to_skull", r.closed_to_skull},
          {"border_to_skull", r.border_to_skull},
          {"icv_border_voxels", r.icv_border_voxels},
          {"skull_closed", r.skull_closed},
          {"seconds", r.seconds}};
}

json balance_json(const mesh::BalanceLabelVolumesReport& r) {
  json tissues = json::array(), left = json::array();
  for (const auto& t : r.labels)
    tissues.push_back({{"name", material_name(t.label)}, {"label", t.label}, {"source_mm3", t.source_volume},
                       {"before_mm3", t.before}, {"after_mm3", t.after}});
  for (uint16_t l : r.short_labels) left.push_back(material_name(l));
  return {{"flips", r.flips},
          {"pushes", r.pushes},
          {"unsupported", r.unsupported},
          {"worst_before_percent", r.worst_before_percent},
          {"worst_after_percent", r.worst_after_percent},
          {"agreement_before", r.agreement_before},
          {"agreement_after", r.agreement_after},
          {"short", left},
          {"tissues", tissues},
          {"seconds", r.seconds}};
}

json head_tissues_json(const LabelVolume& labels) {
  const core::LabelVolumes v = core::label_volumes(labels);
  json out = json::array();
  for (uint16_t l = 0; l < segment::kHeadTissueCount; ++l) {
    const auto c = picture::label_colour(l);
    out.push_back({{"label", l},
                   {"name", segment::head_tissue_name(l)},
                   {"colour", fmt::format("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])},
                   {"voxels", v.count(l)},
                   {"volume_ml", v.volume(l) / 1000}});
  }
  return out;
}

core::TissueTable head_tissue_table() {
  core::TissueTable t;
  for (uint16_t l = 1; l < segment::kHeadTissueCount; ++l) {
    core::Tissue x;
    x.label = l;
    x.name = segment::head_tissue_name(l);
    x.colour = picture::label_colour(l);
    x.simnibs = core::simnibs_tag_for_name(x.name);
    x.sources = {l};
    t.tissues.push_back(std::move(x));
  }
  t.source = "head model";
  core::finish_tissue_table(t);
  return t;
}

namespace {

// The head's rules on a mesh, whose background is its outside.
// Without skull and scalp (a brain-extracted image: the head model meshes its brain tissues only) the
// mesh's outside is where the skull was taken off, so the rules against touching the outside do not apply.
json contacts_section(const std::vector<core::MaterialContact>& all, bool allow_openings) {
  bool shell = false;
  for (const auto& c : all)
    for (uint32_t m : {c.a, c.b}) shell = shell || m == segment::kHeadSkull || m == segment::kHeadScalp;
  std::vector<core::MaterialPair> rules;
  for (auto r : segment::head_forbidden_contacts(allow_openings)) {
    if (!shell && (r.a == segment::kHeadBackground || r.b == segment::kHeadBackground)) continue;
    for (uint32_t* m : {&r.a, &r.b})
      if (*m == segment::kHeadBackground) *m = core::kMeshOutside;
    rules.push_back(r);
  }
  return {{"contacts", contacts_json(all)},
          {"forbidden", contacts_json(core::forbidden_contacts(all, rules))},
          {"outside_rules", shell}};
}

}  // namespace

json mesh_contacts_json(const TetMesh* tet, const HexMesh* hex, bool allow_openings) {
  json j = json::object();
  if (tet) j["tet"] = contacts_section(core::material_contacts(*tet), allow_openings);
  if (hex) j["hex"] = contacts_section(core::material_contacts(*hex), allow_openings);
  return j;
}

json head_report_json(const segment::HeadReport& r) {
  json j;
  j["modality"] = to_string(r.modality);
  j["modality_detected"] = r.modality_detected;
  j["brain_extracted"] = r.brain_extracted;
  j["note"] = r.note;
  j["mask"] = {{"threshold", r.mask.threshold},
               {"background", r.mask.background},
               {"tissue_peak", r.mask.tissue_peak},
               {"voxels", r.mask.voxels},
               {"filled_voxels", r.mask.filled_voxels}};
  if (r.modality == segment::HeadModality::CT) j["ct"] = ct_json(r.ct);
  else j["t1"] = t1_json(r.t1);
  j["eyes"] = eyes_json(r.eyes);
  j["topology"] = topology_json(r.topology);
  json tissues = json::array();
  for (const auto& t : r.tissues) tissues.push_back({{"label", t.label}, {"name", t.name}, {"voxels", t.voxels}, {"volume_ml", t.volume_ml}});
  j["tissues"] = tissues;
  json steps = json::object();
  for (const auto& [name, s] : r.step_seconds) steps[name] = s;
  j["step_seconds"] = steps;
  j["seconds"] = r.seconds;
  return j;
}

}  // namespace hewmesh::pipeline
