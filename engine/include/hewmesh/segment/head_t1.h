// head_layers_t1: the nested layers of a head in a T1-weighted MRI, inside a head mask (head_mask.h).
// In T1 bone and air give no signal, CSF little, grey matter more, white matter and fat most; bone is as
// dark as air and nearly as dark as CSF, so intensity alone cannot tell skull from CSF or air. The layers
// come from intensity classes and position together:
//   1. coarse classes: HEWCVT (segment_volume) with coarse_classes classes over the head mask;
//   2. class roles: deep inside the head (farther than deep_mm from its surface) lies brain only; the two
//      most frequent classes there are GM and WM (the brighter WM); the darkest class is dark (bone, air);
//      the classes between dark and GM are fluid (CSF, and in the scalp the dimmer soft tissue);
//   3. brain: the classes from GM to WM, eroded by brain_erosion_mm to cut the thin bridges to scalp
//      tissue of the same intensity, the largest component, dilated back by brain_erosion_mm + ½ mm
//      within those classes, holes (ventricles) filled;
//   4. intracranial volume (ICV): the brain closed by a ball of sulcal_closing_mm (sulci and fissures
//      hold CSF, and so do the basal cisterns between the temporal lobes, the brainstem and the
//      cerebellum, gaps of one to two centimetres that a smaller ball leaves open, where the dark CSF
//      would otherwise be taken for skull), holes filled slice by slice, plus the fluid voxels connected to it within
//      csf_reach_mm (the subarachnoid CSF over the brain is a few mm thick; the reach stops the CSF from
//      running into the scalp where the skull is thin);
//   5. brain tissues: HEWCVT with 3 classes inside the ICV (CSF, GM, WM by increasing intensity);
//   6. outside the ICV: dark voxels within skull_reach_mm of the ICV are skull, dark voxels beyond it are
//      air (airways and cavities below and in front of the skull), the rest of the head is scalp.
// When the ICV holds more than brain_extracted_fraction of the head mask there is no room for skull and
// scalp: the image is brain-extracted, and step 5 runs on the whole mask (CSF, GM, WM only).
#pragma once
#include <hewmesh/segment/head_distance.h>
#include <hewmesh/segment/segment.h>
#include <hewmesh/volume.h>

#include <cstdint>
#include <vector>

namespace hewmesh::segment {

struct HeadT1Params {
  int coarse_classes = 6;          // step 1, in [4, 12]
  int coarse_iterations = 20;      // step 1's iteration cap, ≥ 1
  double deep_mm = 30;             // step 2, > 0
  double brain_erosion_mm = 1.5;   // step 3, ≥ 0
  double sulcal_closing_mm = 12;   // step 4, ≥ 0
  double csf_reach_mm = 4;         // step 4, ≥ 0
  double skull_reach_mm = 15;      // step 6, > 0
  double brain_extracted_fraction = 0.75;  // in (0, 1]
};

struct HeadT1Report {
  std::vector<double> coarse_centroids;  // step 1, ascending, image units
  int coarse_iterations = 0;
  int dark_class = 0, gm_class = 0, wm_class = 0;  // step 2: coarse classes, 1-based
  int64_t brain_voxels = 0, icv_voxels = 0, head_voxels = 0;
  std::vector<double> brain_centroids;  // step 5: CSF, GM, WM, image units
  int brain_iterations = 0;
  double coarse_seconds = 0, brain_seconds = 0, rules_seconds = 0;
};

struct HeadLayers {
  LabelVolume labels;  // head tissues (head_tissues.h): scalp, skull, CSF, GM, WM, air; no eyes yet
  Mask fluid;          // voxels labelled scalp in the fluid class next to dark (CSF-like), where eyes are looked for
  bool brain_extracted = false;
};

// image: the T1; head: its head mask (same grid). intensity: both HEWCVT runs' params (classes, mask and
// the iteration cap of step 1 are set here). Throws Error(InvalidInput) for params out of range, an
// empty mask, or a head without a deep brain region, and what segment_volume throws.
HeadLayers head_layers_t1(const Volume& image, const Mask& head, const HeadT1Params& params,
                          const SegmentParams& intensity, HeadT1Report& report);

// A mask as the label volume segment_volume takes (1 inside).
LabelVolume mask_labels(const Grid& grid, const Mask& mask);

}  // namespace hewmesh::segment
