// enforce_head_topology: makes a head model's labels (head_tissues.h) nested the way a field solver
// needs them: the brain (GM, WM) inside its CSF, the CSF inside a closed skull. Three steps, each on the
// labels as the previous one left them:
//   0. unless openings are allowed, every CSF, GM or WM voxel on the grid's border becomes skull: where the
//      image cuts the head (the spinal canal and cord at the bottom slice of a head cut at the neck), the
//      skull closes over the cut, so no CSF, GM or WM face lies on the mesh's outer boundary (which
//      `hewmesh check --forbid head` counts as outside) and step 1 puts CSF between the brain and the cap;
//   1. every GM or WM voxel with a neighbour that is not GM, WM or CSF becomes CSF (the brain gives up
//      its outermost voxels where it touched skull, scalp, eyes, air or background);
//   2. unless openings are allowed, every voxel that is not CSF, GM, WM or skull and has a CSF neighbour
//      becomes skull (the skull closes over the CSF where it was missing: scalp, air, eyes or background
//      against the CSF).
// With full connectivity (the default) a neighbour shares a face, an edge or a corner, so afterwards no
// forbidden pair shares even a corner, and the CSF and the skull are at least one voxel thick between
// the tissues they separate: on a grid of one voxel per mesh cell (the labels downsampled to the mesh
// step), each layer is at least one mesh cell thick. Voxels outside the grid are no one's neighbours; with
// openings allowed a head cut by the grid's border stays open there (reported as icv_border_voxels).
#pragma once
#include <hewmesh/core/material_contacts.h>
#include <hewmesh/volume.h>

#include <cstdint>
#include <vector>

namespace hewmesh::segment {

struct HeadTopologyParams {
  bool allow_openings = false;  // skip pass 2: CSF may touch scalp, eyes, air or background
  core::ContactConnectivity connectivity = core::ContactConnectivity::Full;
};

struct HeadTopologyReport {
  std::vector<core::MaterialContact> forbidden_before;  // face contacts the rules forbid, on input
  std::vector<core::MaterialContact> forbidden_after;   // the same after the passes (empty when they held)
  int64_t brain_to_csf = 0;       // pass 1: GM/WM voxels that became CSF
  int64_t closed_to_skull = 0;    // pass 2: voxels that became skull
  int64_t border_to_skull = 0;    // step 0: CSF, GM or WM voxels on the grid's border that became skull
  int64_t icv_border_voxels = 0;  // CSF, GM or WM voxels on the grid's border afterwards (0 unless openings are allowed)
  bool skull_closed = false;      // no face contact of CSF, GM or WM with background, scalp, eyes or air
  double seconds = 0;
};

// labels: head tissue labels (values above kHeadAir are left alone and count as "other" tissue).
HeadTopologyReport enforce_head_topology(LabelVolume& labels, const HeadTopologyParams& params = {});

// Face contacts of `labels` that the head rules forbid (head_forbidden_contacts(allow_openings)).
std::vector<core::MaterialContact> head_forbidden_face_contacts(const LabelVolume& labels, bool allow_openings);

}  // namespace hewmesh::segment
