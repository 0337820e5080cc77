// Segmentation accuracy metrics of the paper's section 5: segmentation accuracy SA (eq. 12), boundary
// recall BR (eq. 13), per-class Dice and the confusion matrix, and the segmentation coefficient of
// variation SCV over runs (eq. 14).
//
// seg and truth share one grid; labels are class indices in [0, classes), or with classes = 0 any labels
// 0..65535: the confusion matrix and Dice then cover only the labels present in the evaluated voxels
// (`labels`, ascending), so memory follows their number, not the largest value. Voxels are evaluated where
// `region` (optional, same grid) is non-zero, else everywhere. A boundary voxel is one with a 6-neighbour
// of a different label (in its own image, over the whole grid); BR is the fraction of evaluated truth
// boundary voxels that have a segmentation boundary voxel within Euclidean distance `br_radius` voxels
// (2 in the paper).
#pragma once
#include <hewmesh/volume.h>

#include <cstdint>
#include <span>
#include <vector>

namespace hewmesh::segment {

struct SegmentationScores {
  int classes = 0;                 // rows (and columns) of the confusion matrix
  std::vector<uint16_t> labels;    // the label of each row / column / Dice entry
  int64_t evaluated = 0;
  std::vector<int64_t> confusion;  // classes × classes, row = truth, column = segmentation
  double sa = 0;                   // percent
  double br = 0;                   // percent
  int64_t truth_boundary = 0, boundary_hits = 0;
  std::vector<double> dice;        // per class, in [0,1]; NaN-free: a class absent from both gets 1
  // By row and column index (the labels labels[truth], labels[seg]).
  int64_t confusion_at(int truth, int seg) const {
    return confusion[static_cast<std::size_t>(truth * classes + seg)];
  }
};

SegmentationScores evaluate_segmentation(const LabelVolume& seg, const LabelVolume& truth, const LabelVolume* region,
                                         int classes, double br_radius = 2.0);

// SCV (eq. 14) in percent: population standard deviation / mean of the minimised energies.
double segmentation_coefficient_of_variation(std::span<const double> energies);

}  // namespace hewmesh::segment
