// balance_label_volumes: brings the volumes of a coarse label grid back to those of the fine labels it was
// downsampled from (downsample_labels.h), without breaking contact rules that were enforced on it since.
//
// Why: a head model's rules (segment/head_topology.h) are enforced again on the meshing grid, where they
// turn a whole coarse voxel wherever a layer thinner than one lost the majority vote: on a 3 mm grid of a
// 1 mm head the skull and the CSF grow by a third and grey matter loses an eighth. The meshes keep their
// grid's volumes, so without this the head model's tissues are that far from the segmentation's.
//
// How: each coarse voxel's fine votes (how many of its block's source voxels have each label) are counted
// again. While a label is short of its source volume by more than half a coarse voxel, it takes one coarse
// voxel from the nearest label (along chains of touching labels: grey matter passes volume on from CSF
// to white matter) that has more than half a coarse voxel too much. Each link "a gives a voxel to b" takes
// its best candidate: a voxel labelled a with at least two face neighbours b (so labels grow into dents
// of their interfaces, never as one-cell spikes, which dual contouring would make into bumps that the
// tet improver cannot clear), the most votes for b less those for a first, then the most face
// neighbours b, then the lowest index. A candidate is valid only if, relabelled b, it has no forbidden pair with any
// neighbour (faces, or faces, edges and corners with Full connectivity; voxels past the grid's border
// count as `outside` when that is set). So the rules that held still hold. A label no valid chain reaches
// gets a push: a cell c touching it would be valid but for neighbours of a third label (grey matter short
// behind a CSF shell one cell thick: a CSF cell may not turn grey where it touches the skull), so those
// neighbours take c's label and c the short one; the shell moves out by a cell, and the third label is
// made up along its own chains (skull from scalp, scalp from the background's extra at the border). A
// push needs every blocker to keep the rules with c's label and each blocker label to have the volume
// or a chain to a giver. Labels neither reaches stay short (the report says so). A coarse voxel counts
// whole, also where a partial block at the far border reaches past the fine grid (the mesh covers it
// whole): the volumes aimed at are the fine labels' own, so the border's extra volume is taken off
// elsewhere. Deterministic; single-threaded (a 3 mm grid
// of a 1 mm head balances in about 0.1 s; the head CT, with 3,400 pushes, in 0.5 s).
#pragma once
#include <hewmesh/core/material_contacts.h>
#include <hewmesh/volume.h>

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace hewmesh::mesh {

struct BalanceLabelVolumesParams {
  std::vector<core::MaterialPair> forbidden;  // label pairs that may not touch (either order)
  core::ContactConnectivity connectivity = core::ContactConnectivity::Full;
  std::optional<uint16_t> outside;  // the label the grid's outside counts as for the rules (none: no neighbour)
  // A label whose own volume does not count (a head's background): it gives volume only when it has too
  // much, and once no label is short it takes what the others still have too much (the coarse grid
  // covers more than the fine one where partial blocks reach past its far border, so the volumes cannot
  // all match). none: labels with too much keep it once none is short.
  std::optional<uint16_t> sink;
};

struct BalancedLabel {
  uint16_t label = 0;
  double source_volume = 0;      // mm³ of the fine labels
  double before = 0, after = 0;  // mm³ of the coarse grid before and after
};

struct BalanceLabelVolumesReport {
  int64_t flips = 0;            // coarse voxels relabelled (pushes included)
  int64_t pushes = 0;           // pushes made (each flips a cell and its blockers)
  int64_t unsupported = 0;      // of them, given a label none of their block's source voxels has
  std::vector<BalancedLabel> labels;  // every label of either grid, ascending
  std::vector<uint16_t> short_labels;  // labels left short by more than half a coarse voxel (no valid chain), not the sink
  double worst_before_percent = 0, worst_after_percent = 0;  // max |coarse − source| / source over labels but 0
  double agreement_before = 0, agreement_after = 0;  // fine voxels whose coarse voxel has their label, fraction
  double seconds = 0;
};

// coarse: downsample_labels(fine, steps) as later changed (its dims must be ceil(fine dims / steps)).
BalanceLabelVolumesReport balance_label_volumes(LabelVolume& coarse, const LabelVolume& fine,
                                                const std::array<int, 3>& steps,
                                                const BalanceLabelVolumesParams& params);

}  // namespace hewmesh::mesh
