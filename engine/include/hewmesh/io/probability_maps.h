// Probability maps to labels: tissue probability maps made by another tool (SPM's c1..c6, FSL FAST's
// pve_*, SynthSeg's or charm's posteriors), one 3D file per tissue or one 4D file with a volume per tissue,
// turned into a label volume by the arg-max rule with a background threshold: each voxel gets the label of
// its most probable map, or 0 (background) where that largest probability is below `threshold` (ties go
// to the map listed first). The maps are read one at a time (read_volume, any format it reads), so memory
// holds one map and the running maximum, not all of them.
//
// Command-line form (parse_probability_spec): "NAME=FILE,NAME=FILE,..." (3D files, named tissues) or
// "FILE" (one 4D file whose volumes are, in order, the tissues of a table). resolve_probability_maps
// matches the names to a tissue table's tissues (by name; the table is made up in the given order, labels
// 1, 2, ..., when it is empty), or the volumes of the 4D file to the table's tissues in ascending label
// order (label 0 included when the table has it; the counts must agree).
#pragma once
#include <hewmesh/core/tissue_table.h>
#include <hewmesh/io/volume_io.h>

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hewmesh::io {

struct ProbabilityMap {
  std::filesystem::path file;
  std::optional<int> volume;  // the volume of a 4D file (0-based); unset: the file is 3D
  uint16_t label = 0;         // the label its voxels get
};

struct ProbabilitySpec {
  std::vector<std::pair<std::string, std::filesystem::path>> named;  // NAME=FILE items, in order
  std::filesystem::path single;                                       // or one 4D file
};

// Throws Error(InvalidInput) naming the option for an empty spec, an item without '=' among several, an
// empty name or file, or a name given twice.
ProbabilitySpec parse_probability_spec(std::string_view s);

// The maps of a spec. table: with named files, an empty table is filled (names in order, labels 1..K,
// each its own source); a given table must name every map. With a 4D file the table is required and its
// tissue count must equal the file's volume count. Reads the 4D file's header through read_volume.
// Throws Error(InvalidInput) for a name not in the table, a missing table or a count mismatch.
std::vector<ProbabilityMap> resolve_probability_maps(const ProbabilitySpec& spec, core::TissueTable& table,
                                                     const ReadOptions& opts = {});

struct ProbabilityLabelsReport {
  std::vector<int64_t> voxels;  // voxels that took each map's label, in map order
  int64_t background = 0;       // voxels whose largest probability is below the threshold
};

// The arg-max labels of maps (at least one) on their common grid. threshold in [0, 1]. Throws
// Error(InvalidInput) naming the file for a grid that differs from the first map's, or for values outside
// [0, 1] (beyond rounding: a map of 0..255 that is not scaled to probabilities), and as read_volume does.
LabelVolume labels_from_probability_maps(const std::vector<ProbabilityMap>& maps, double threshold = 0.5,
                                         const ReadOptions& opts = {}, ProbabilityLabelsReport* report = nullptr);

}  // namespace hewmesh::io
