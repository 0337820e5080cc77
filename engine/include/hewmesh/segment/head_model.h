// segment_head: a whole-head image (T1-weighted MRI or CT) to the tissue labels of a head model for a
// field solver (EEG/MEG source analysis, TMS/tDCS): scalp, skull, CSF, grey and white matter, air
// cavities and eyes where the image shows them (head_tissues.h gives the label values), nested as a
// solver needs them (head_topology.h). The method, "nested shells around HEWCVT", is described with its
// reasons in docs/method/head_model.md:
//   1. the head mask (head_mask.h);
//   2. the layers: T1 (head_t1.h): HEWCVT with more classes over the head, the brain as the largest
//      brain-intensity body once thin bridges are cut, the intracranial volume as its closed envelope
//      plus the fluid next to it, the skull as the dark layer around that, air as dark tissue beyond the
//      skull's reach, HEWCVT again inside the intracranial volume for CSF, GM and WM; CT (head_ct.h):
//      Hounsfield ranges for bone and air, the intracranial volume as the soft tissue enclosed by bone,
//      HEWCVT inside it;
//   3. the eyes (head_eyes.h): compact fluid-filled balls outside the skull;
//   4. the topology (head_topology.h).
// A T1 that holds only a brain (brain-extracted) is recognised (the intracranial volume fills most of
// the head mask) and gets CSF, GM and WM only; the report says so.
#pragma once
#include <hewmesh/segment/head_ct.h>
#include <hewmesh/segment/head_eyes.h>
#include <hewmesh/segment/head_mask.h>
#include <hewmesh/segment/head_t1.h>
#include <hewmesh/segment/head_topology.h>
#include <hewmesh/segment/segment.h>
#include <hewmesh/volume.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace hewmesh::segment {

enum class HeadModality { Auto, T1, CT };
const char* to_string(HeadModality m) noexcept;    // "auto" | "t1" | "ct"
HeadModality parse_head_modality(const std::string& s);  // throws Error(InvalidInput) for another word

// CT when at least ct_low_fraction of the voxels are below −500 (air in Hounsfield units: a CT's
// background and cavities) and the minimum is at most −900; T1 otherwise (MR magnitudes are ≥ 0).
HeadModality detect_head_modality(const Volume& image, double ct_low_fraction = 0.05);

struct HeadParams {
  HeadModality modality = HeadModality::Auto;
  bool allow_openings = false;  // head_topology.h: the skull need not close over the CSF
  bool topology = true;         // false: labels as the layer rules give them, no enforcement
  bool eyes = true;             // look for the eyes
  // The intensity model of both HEWCVT runs (method, λ, ω, bias field, iterations, threads); classes,
  // mask and progress are set by each step. Default: segment.h's defaults.
  SegmentParams intensity;
  HeadMaskParams mask;
  HeadT1Params t1;
  HeadCtParams ct;
  HeadEyeParams eye;
  HeadTopologyParams topology_params;  // allow_openings is taken from above
};

struct HeadTissueCount {
  uint16_t label = 0;
  std::string name;
  int64_t voxels = 0;
  double volume_ml = 0;
};

struct HeadReport {
  HeadModality modality = HeadModality::T1;  // the modality used
  bool modality_detected = false;            // true when it came from detect_head_modality
  bool brain_extracted = false;              // T1 without skull or scalp: CSF, GM and WM only
  std::string note;                          // one line for the person when something is unusual ("" otherwise)
  HeadMaskResult mask;                       // its mask field emptied
  HeadT1Report t1;                           // T1 only
  HeadCtReport ct;                           // CT only
  HeadEyeReport eyes;
  HeadTopologyReport topology;
  std::vector<HeadTissueCount> tissues;      // every head tissue, background included, in label order
  std::vector<std::pair<std::string, double>> step_seconds;  // "mask", "layers", "eyes", "topology"
  double seconds = 0;
};

struct HeadResult {
  LabelVolume labels;  // head tissue labels (head_tissues.h) on the image's grid
  HeadReport report;
};

// image: a whole-head T1 (any positive scale) or CT (Hounsfield units), finite values. Throws
// Error(InvalidInput) for an empty image, one without a background to find the head in, or params out
// of range, and what segment_volume throws.
HeadResult segment_head(const Volume& image, const HeadParams& params = {});

// Per-tissue voxel counts and volumes of head labels, every head tissue listed.
std::vector<HeadTissueCount> head_tissue_counts(const LabelVolume& labels);

}  // namespace hewmesh::segment
