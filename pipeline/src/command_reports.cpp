#include <hewmesh/pipeline/command_reports.h>

#include <fmt/format.h>

#include <cmath>
#include <cstddef>

namespace hewmesh::pipeline {

using json = nlohmann::json;

json segment_report_json(const segment::SegmentReport& r) {
  json j;
  j["method"] = to_string(r.method);
  j["classes"] = r.classes;
  j["lambda"] = r.lambda;
  j["noise_sigma"] = r.noise_sigma;
  j["noise_to_contrast"] = r.noise_to_contrast;
  j["noise_filter_weight"] = r.noise_filter_weight;
  j["omega"] = r.omega;
  j["seed"] = r.seed;
  j["init"] = r.init;
  j["bias"] = r.bias;
  j["bias_degree"] = r.bias_degree;
  j["bias_mode"] = r.bias_mode;
  json cand = json::array();
  for (const auto& c : r.bias_candidates)
    cand.push_back({{"degree", c.degree},
                    {"terms", c.terms},
                    {"heldout_gain", c.heldout_gain},
                    {"cross_class_gain", c.cross_class_gain},
                    {"heldout_fraction", c.heldout_fraction},
                    {"cross_class_fraction", c.cross_class_fraction},
                    {"log_sd", c.log_sd}});
  j["bias_selection"] = {{"degree_history", r.bias_degree_history},
                         {"candidates", cand},
                         {"classes_scored", r.bias_classes_scored},
                         {"reason", r.bias_reason}};
  j["interior_centroids"] = r.interior_centroids;
  j["bias_log_sd"] = r.bias_log_sd;
  j["iterations"] = r.iterations;
  j["converged"] = r.converged;
  j["energy_history"] = r.energy_history;
  j["changed_history"] = r.changed_history;
  j["final_energy"] = r.final_energy;
  j["centroids"] = r.centroids;
  j["class_voxels"] = r.class_voxels;
  j["class_volumes_mm3"] = r.class_volumes_mm3;
  j["pv_volumes"] = {{"volumes_mm3", r.pv_volumes_mm3},
                     {"rounds", r.volume_rounds},
                     {"changed_voxels", r.volume_changed_voxels},
                     {"gap", r.volume_gap},
                     {"stop", r.volume_stop}};
  j["seconds_volumes"] = r.seconds_volumes;
  j["merged_segments"] = r.merged_segments;
  j["merged_voxels"] = r.merged_voxels;
  j["min_segment_voxels"] = r.min_segment_voxels;
  j["bias_range"] = {r.bias_min, r.bias_max};
  j["seconds"] = r.seconds;
  j["seconds_per_iteration"] = r.seconds_per_iteration;
  j["seconds_bias"] = r.seconds_bias;
  j["seconds_merge"] = r.seconds_merge;
  json k = json::object();
  for (const auto& [name, s] : r.kernel_seconds) k[name] = s;
  j["kernel_seconds"] = k;
  j["device"] = r.device;
  return j;
}

namespace {

template <class Issue>
json examples_json(const std::vector<Issue>& examples) {
  json ex = json::array();
  for (const auto& e : examples)
    ex.push_back({{"kind", e.kind}, {"material", e.material}, {"location", {e.location[0], e.location[1], e.location[2]}}, {"detail", e.detail}});
  return ex;
}

template <class Report>
std::string first_example(const Report& c) {
  if (c.examples.empty()) return {};
  const auto& e = c.examples[0];
  return fmt::format("first: {} (material {}) at ({:.3f}, {:.3f}, {:.3f}) mm, {}", e.kind, e.material, e.location[0], e.location[1],
                     e.location[2], e.detail);
}

}  // namespace

json tet_check_report_json(const core::TetMeshCheckReport& c) {
  return {{"ok", c.ok()},
          {"vertices", c.vertices},
          {"tets", c.tets},
          {"materials", c.materials},
          {"boundary_faces", c.boundary_faces},
          {"interface_faces", c.interface_faces},
          {"bad_tets", c.bad_tets},
          {"non_positive_tets", c.non_positive_tets},
          {"overshared_faces", c.overshared_faces},
          {"misoriented_faces", c.misoriented_faces},
          {"open_edges", c.open_edges},
          {"non_manifold_edges", c.non_manifold_edges},
          {"non_manifold_vertices", c.non_manifold_vertices},
          {"unused_vertices", c.unused_vertices},
          {"duplicate_vertices", c.duplicate_vertices},
          {"examples", examples_json(c.examples)}};
}

json hex_check_report_json(const core::HexMeshCheckReport& c) {
  return {{"ok", c.ok()},
          {"vertices", c.vertices},
          {"hexes", c.hexes},
          {"materials", c.materials},
          {"boundary_faces", c.boundary_faces},
          {"interface_faces", c.interface_faces},
          {"doublets", c.doublets},
          {"bad_hexes", c.bad_hexes},
          {"non_positive_hexes", c.non_positive_hexes},
          {"overshared_faces", c.overshared_faces},
          {"misoriented_faces", c.misoriented_faces},
          {"open_edges", c.open_edges},
          {"non_manifold_edges", c.non_manifold_edges},
          {"non_manifold_vertices", c.non_manifold_vertices},
          {"unused_vertices", c.unused_vertices},
          {"duplicate_vertices", c.duplicate_vertices},
          {"examples", examples_json(c.examples)}};
}

std::string tet_check_failure(const std::string& what, const core::TetMeshCheckReport& c) {
  return what + ": the mesh breaks its invariants: " + c.summary() + first_example(c);
}

std::string hex_check_failure(const std::string& what, const core::HexMeshCheckReport& c) {
  return what + ": the hex mesh breaks its invariants: " + c.summary() + first_example(c);
}

json tet_intersections_report_json(const core::TetSurfaceIntersectionReport& x) {
  json e = json::array();
  for (std::size_t k = 0; k < x.search.pairs.size() && k < 20; ++k) {
    const auto& pr = x.search.pairs[k];
    e.push_back({{"faces", {x.faces[static_cast<std::size_t>(pr.a)], x.faces[static_cast<std::size_t>(pr.b)]}},
                 {"location", {pr.location.x(), pr.location.y(), pr.location.z()}}});
  }
  return {{"pairs", static_cast<long long>(x.search.count())},
          {"boundary_boundary", x.boundary_boundary},
          {"interface_boundary", x.interface_boundary},
          {"interface_interface", x.interface_interface},
          {"surface_faces", x.search.faces},
          {"seconds", x.search.seconds},
          {"faces_seconds", x.faces_seconds},
          {"examples", e}};
}

json surface_crossings_json(const quality::RepairSurfaceCrossingsReport& r) {
  return {{"found", r.found},   {"left", r.left},         {"rounds", r.rounds},
          {"parted", r.parted}, {"halved", r.halved}, {"reverted", r.reverted}, {"blocked", r.blocked},
          {"inherited", r.inherited}, {"tested_faces", r.tested_faces}, {"seconds", r.seconds}};
}

json after_repair_json(const quality::ImproveTetMeshReport& r) {
  return {{"moved_vertices", r.repair_moved_vertices}, {"short_tets", r.repair_short_tets},
          {"left_tets", r.repair_left_tets}, {"kept", r.repair_cleanup_kept}, {"seconds", r.repair_cleanup_seconds}};
}

std::string tet_intersections_failure(const std::string& what, const core::TetSurfaceIntersectionReport& x) {
  const auto& pr = x.search.pairs.front();
  return fmt::format("{}: {} pairs of surface faces intersect ({} boundary/boundary, {} interface/boundary, {} "
                     "interface/interface), the first near ({:.3f}, {:.3f}, {:.3f}) mm: the mesh overlaps itself",
                     what, static_cast<long long>(x.search.count()), x.boundary_boundary, x.interface_boundary,
                     x.interface_interface, pr.location.x(), pr.location.y(), pr.location.z());
}

json hex_quality_report_json(const core::HexQualityReport& q) {
  json mats = json::object();
  for (const auto& m : q.materials) mats[std::to_string(m.material)] = {{"elements", m.elements}, {"volume", m.volume}};
  return {{"vertices", q.vertices},
          {"elements", q.elements},
          {"materials", mats},
          {"scaled_jacobian_min", q.scaled_jacobian_min},
          {"scaled_jacobian_mean", q.scaled_jacobian_mean},
          {"condition_max", std::isfinite(q.condition_max) ? json(q.condition_max) : json(nullptr)},
          {"condition_mean", std::isfinite(q.condition_mean) ? json(q.condition_mean) : json(nullptr)},
          {"inverted", q.inverted},
          {"histogram", {{"scaled_jacobian", {{"range", {0.0, 1.0}}, {"counts", q.scaled_jacobian_histogram}}}}}};
}

json tissue_sizes_json(const std::vector<mesh::TissueSizeStats>& sizes, const core::TissueTable& table) {
  json out = json::array();
  for (const auto& t : sizes) {
    json j = {{"material", t.material},
              {"size_asked_mm", t.size_asked > 0 ? json(t.size_asked) : json()},
              {"level_cap", t.level_cap},
              {"leaf_edge_mm", t.leaf_edge},
              {"clamped", t.clamped},
              {"coarsest_level", t.coarsest_level},
              {"tets", t.tets},
              {"mean_edge_mm", t.mean_edge},
              {"max_edge_mm", t.max_edge}};
    if (!table.empty()) j["name"] = table.name(t.material);
    out.push_back(std::move(j));
  }
  return out;
}

std::vector<std::string> clamped_size_notes(const std::vector<mesh::TissueSizeStats>& sizes, const core::TissueTable& table) {
  std::vector<std::string> out;
  for (const auto& t : sizes)
    if (t.clamped)
      out.push_back(fmt::format("--size {}={:g} mm is below one voxel of the meshing grid ({:g} mm): meshed at one voxel",
                                table.empty() ? std::to_string(t.material) : table.name(t.material), t.size_asked, t.leaf_edge));
  return out;
}

}  // namespace hewmesh::pipeline
