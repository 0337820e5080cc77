// parse_tissue_sizes: the per-tissue element sizes of the adaptive tet mesh (`hewmesh mesh --adaptive
// --size SPEC`, `hewmesh run --adaptive --size SPEC`; dual_contour_tet_adaptive.h says what a size does).
//
// SPEC is "ITEM,ITEM,...", each ITEM "NAME=MM": NAME is a tissue of `names` (its exact name, else the
// one name equal to it ignoring case), a label number 0..65535, or "default" (the size of every material
// not named); MM a length in mm, positive and finite. Spaces round the items, names and numbers are
// ignored. A size is an upper bound on the leaf edge; a size smaller than one voxel is not an error here
// (the mesher clamps it to one voxel and reports so).
//
// Input: spec non-empty; names may be empty (label numbers only). Output: one TissueSize per tissue named,
// ascending material, and default_size (0 when "default" is absent). Throws Error(InvalidInput) with the
// offending item in the message for an empty spec or item, an item without '=', an unknown name, a size
// that is not a positive finite number, or a tissue (or default) given twice.
#pragma once
#include <hewmesh/core/tissue_table.h>

#include <cstdint>
#include <string_view>
#include <vector>

namespace hewmesh::mesh {

// No leaf of `material` has an edge longer than mm (see dual_contour_tet_adaptive.h).
struct TissueSize {
  uint16_t material = 0;
  double mm = 0;
};

struct TissueSizes {
  std::vector<TissueSize> sizes;  // at most one per material
  double default_size = 0;        // mm for the materials not in sizes; 0: none (max_level alone)
  bool empty() const { return sizes.empty() && default_size == 0; }
};

TissueSizes parse_tissue_sizes(std::string_view spec, const core::TissueTable& names = {});

}  // namespace hewmesh::mesh
