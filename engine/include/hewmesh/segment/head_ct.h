// head_layers_ct: the nested layers of a head in a CT (Hounsfield units), inside a head mask
// (head_mask.h). In CT bone is far brighter than soft tissue and air far darker, so the hard tissues come
// from ranges and the soft ones from HEWCVT:
//   0. a holder or table in contact with the head is cut off: the head mask is opened by a ball of
//      detach_mm, its largest component kept and grown back by detach_mm + 1 mm inside the mask;
//   1. bone: HU above bone_hu; air: HU below air_hu (inside the head mask: sinuses, mastoid cells,
//      airways); soft tissue: the rest of the head;
//   2. the intracranial volume (ICV): the largest face-connected body of soft tissue enclosed by bone,
//      i.e. whose rays meet bone before leaving the head in at least enclosed_directions of the 26 grid
//      directions (head_enclosure.h: gaps in the vault, sutures and foramina let only a few rays out,
//      while from the scalp about half the rays leave the head), holes filled in 3D (calcifications of
//      the pineal gland, choroid plexus or falx are not skull);
//   3. brain tissues: HEWCVT with 4 classes inside the ICV on the HU clamped to [brain_window_low,
//      brain_window_high]: by increasing density CSF, WM, GM (grey matter is the denser in CT) and a
//      dense class of partial volume with the inner table (and vessels, calcifications), which is
//      labelled CSF, the tissue lining the skull; no bias field: a CT has no receive-coil shading;
//   4. the partial-volume rind: a voxel part CSF and part grey matter has the HU of white matter (CSF <
//      WM < GM), so where the cortex meets the subarachnoid CSF a shell of mixed voxels takes the WM
//      class all round the brain. White matter lies under the cortex, never within wm_min_depth_mm of
//      the ICV's border (the inner table): WM voxels there go to CSF or GM, whichever centroid their HU
//      is nearer (0: off);
//   5. outside the ICV: bone is skull, air is air, soft tissue is scalp.
#pragma once
#include <hewmesh/segment/head_t1.h>
#include <hewmesh/segment/segment.h>
#include <hewmesh/volume.h>

#include <cstdint>
#include <vector>

namespace hewmesh::segment {

struct HeadCtParams {
  double bone_hu = 300;             // > air_hu
  double air_hu = -300;
  int enclosed_directions = 22;     // of 26, in [1, 26]
  double brain_window_low = -20;    // HU, < brain_window_high
  double brain_window_high = 60;
  double eye_fluid_low = -15;       // HU of the vitreous body on the 1 mm-smoothed image (head_eyes.h)
  double eye_fluid_high = 35;
  double detach_mm = 3;             // the head mask is opened by this ball to cut off a holder; ≥ 0
  double wm_min_depth_mm = 4;       // step 4; ≥ 0 (0: off)
};

struct HeadCtReport {
  int64_t bone_voxels = 0, air_voxels = 0, icv_voxels = 0, head_voxels = 0;
  int64_t detached_voxels = 0;           // head-mask voxels cut off with a holder or table
  std::vector<double> brain_centroids;   // CSF, WM, GM, dense in HU
  int64_t rind_to_csf = 0, rind_to_gm = 0;  // step 4: WM voxels near the inner table relabelled
  int brain_iterations = 0;
  double brain_seconds = 0, rules_seconds = 0;
};

// image: the CT in HU; head: its head mask (same grid; updated by the detach step). intensity: the
// HEWCVT params of step 3 (classes, mask and the bias field are set here). Throws Error(InvalidInput)
// for params out of range or when no soft tissue is enclosed by bone, and what segment_volume throws.
HeadLayers head_layers_ct(const Volume& image, Mask& head, const HeadCtParams& params, const SegmentParams& intensity,
                          HeadCtReport& report);

}  // namespace hewmesh::segment
