// find_eyes: the eyeballs of a head model, where the image shows them. An eyeball is a ball of fluid
// (vitreous body: dark like CSF in T1, water density in CT) of about 12 mm radius, outside the skull in
// the orbit's fat. Among the fluid-intensity voxels outside the skull (the caller's `fluid`):
//   1. an opening by a ball of opening_mm removes the layers thinner than 2·opening_mm (skin, the dimmer
//      scalp tissue) and keeps balls;
//   2. each remaining face-connected component away from the grid's border is a candidate; it may be an
//      eye when its equivalent-sphere radius (3V/4π)^⅓ is within [min_radius_mm, max_radius_mm] and it
//      is round: its largest inscribed ball's radius is at least min_roundness times that radius;
//   3. eyes come in pairs: of the pairs of such candidates whose centres are pair_min_mm to pair_max_mm
//      apart and whose volumes differ by at most a factor max_volume_ratio, the roundest (largest sum of
//      roundness) is kept (no pair: no eyes), grown back by opening_mm + ½ mm through fluid, holes filled
//      (the lens), and labelled eyes wherever it is scalp.
#pragma once
#include <hewmesh/segment/head_distance.h>
#include <hewmesh/volume.h>

#include <array>
#include <cstdint>
#include <vector>

namespace hewmesh::segment {

struct HeadEyeParams {
  double opening_mm = 4;       // > 0
  double min_radius_mm = 8;    // 0 < min ≤ max
  double max_radius_mm = 15;
  double min_roundness = 0.55;  // in (0, 1]
  double pair_min_mm = 45;      // 0 ≤ min ≤ max: distance between the two eyes' centres
  double pair_max_mm = 85;
  double max_volume_ratio = 1.6;  // ≥ 1
};

struct HeadEyeReport {
  int candidates = 0;                           // components after the opening, away from the border
  int eye_sized = 0;                            // of them, eye-sized and round
  std::vector<double> volume_ml;                // per eye found, after growing back
  std::vector<double> roundness;                // per eye found
  std::vector<std::array<double, 3>> centre_mm;  // per eye found, world coordinates
  double seconds = 0;
};

// fluid: grid.voxel_count() flags; labels: head tissue labels on the same grid (scalp voxels of the eyes
// become kHeadEyes). Returns the number of eyes found (0 or 2). Throws Error(InvalidInput) for params out of range.
int find_eyes(const Grid& grid, const Mask& fluid, LabelVolume& labels, const HeadEyeParams& params, HeadEyeReport& report);

}  // namespace hewmesh::segment
