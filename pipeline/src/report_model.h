// Private to the report writer: what report.html shows, read out of a report.json object once, so that
// the sections format plain values instead of walking JSON. Every field may be missing in a report of
// an earlier or a partial run (an older report has no "tissues" and no totals.stages; --mesh tet has no
// hex stage); missing values are empty optionals or empty vectors.
#pragma once
#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace hewmesh::pipeline::report {

// The bounds the pipeline's meshes are made to meet, from the engine's defaults: the tet improver's
// rescue bounds (quality::ImproveTetMeshParams: rescue_min_dihedral, rescue_max_dihedral,
// rescue_joe_liu), the hex stage's corner-quality floor q = min(SJ, 3/κ) (quality::MoveTowardsParams::
// min_quality: SJ ≥ q and κ ≤ 3/q) and its per-material volume guard (MoveTowardsParams::
// max_volume_change), applied to both meshes' volumes against the segmentation's voxels.
struct QualityBounds {
  double min_dihedral = 0, max_dihedral = 0;  // degrees
  double joe_liu = 0;
  double scaled_jacobian = 0;
  double condition = 0;
  double volume_percent = 0;  // |mesh − voxels| / voxels per tissue, percent
};
QualityBounds pipeline_bounds();

struct Tissue {
  int label = 0;
  std::string name, colour;  // colour "#rrggbb"
  int64_t voxels = 0;
  double volume_ml = 0;
  std::optional<double> tet_ml, hex_ml;  // the final meshes' volume of this material
  std::optional<double> tet_deviation_percent() const;
  std::optional<double> hex_deviation_percent() const;
};

// One measure of one mesh against its bound.
struct Check {
  std::string mesh;     // "tet" or "hex"
  std::string measure;  // "min dihedral angle"
  std::string value;    // formatted with its unit
  std::string bound;    // "≥ 20°"
  bool pass = false;
};

struct Stage {
  std::string name;
  double start = 0, seconds = 0;  // seconds since the run started, and its own time
  bool overlapped = false;        // ran beside other stages
};

struct Model {
  std::string input_name, input_path, input_format, input_type;
  std::optional<std::array<int64_t, 3>> dims;
  std::optional<std::array<double, 3>> spacing;
  std::vector<Tissue> tissues;  // label 0 (background) included
  std::optional<int64_t> tets, tet_vertices, hexes, hex_vertices;
  std::vector<std::string> tet_files, hex_files;
  std::vector<Check> checks;
  std::vector<Stage> stages;  // in the order they ran
  std::optional<double> total_seconds;
  std::string device, version;
  int short_checks() const;
};

Model read_model(const nlohmann::json& report);

// The stages' names in the order run_pipeline runs them (for reports without totals.stages).
const std::vector<std::string>& stage_order();

// The value at a path of keys, or null when any key is missing ({"stages", "improve", "after"}).
const nlohmann::json& at(const nlohmann::json& j, std::initializer_list<const char*> path);
std::optional<double> number_at(const nlohmann::json& j, std::initializer_list<const char*> path);

}  // namespace hewmesh::pipeline::report
