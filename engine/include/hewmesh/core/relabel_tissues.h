// relabel_tissues: a label volume made by another tool, relabelled by a tissue table: each voxel whose
// label is a source of a tissue gets that tissue's label (several sources merge into one tissue); label
// 0 stays background unless a tissue lists it as a source; any other label is "unlisted".
//   labels  any label volume (values 0..65535)
//   table   a finished table (finish_tissue_table)
//   what    the volume's name for messages (its file)
// Returns a volume on the same grid. With UnlistedLabels::Error an unlisted label throws
// Error(InvalidInput) "<what>: labels a (n voxels), b (m voxels), ... are not in the tissue table
// <table.source>; ..." (the first few, ascending); with Background they become 0 and are counted in the
// report.
#pragma once
#include <hewmesh/core/tissue_table.h>
#include <hewmesh/volume.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace hewmesh::core {

enum class UnlistedLabels { Error, Background };
UnlistedLabels parse_unlisted_labels(std::string_view s);  // "error" | "background"; throws Error(InvalidInput)
const char* to_string(UnlistedLabels u) noexcept;

struct RelabelReport {
  std::vector<uint16_t> unlisted;   // input labels not in the table (ascending), made background
  int64_t unlisted_voxels = 0;      // their voxels
};

LabelVolume relabel_tissues(const LabelVolume& labels, const TissueTable& table, UnlistedLabels unlisted,
                            const std::string& what, RelabelReport* report = nullptr);

}  // namespace hewmesh::core
