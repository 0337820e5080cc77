// Step (4) of HEWCVT-3D for a label volume too large for memory: merge_small_segments with every voxel
// clustered, the volume read and written one block at a time. The result is the in-memory one voxel for
// voxel, and so is the report: 6-connected components of equal labels; a component smaller than
// min_voxels that is not the largest of its label (biggest size, ties to the smallest first voxel in scan
// order x + nx·(y + ny·z)) takes the label it shares the most faces with (6-neighbour pairs, ties to the
// lower label), or keeps its own if it touches no other label; passes repeat (at most max_passes) until
// nothing merges; min_voxels ≤ 1 does nothing (and reads nothing).
//
// Each pass sweeps the blocks twice in order z, y, x. The first labels each block's components, settles
// those inside one block there, and joins the components that touch an inner block face with a
// union-find over those alone, summing sizes, first voxels and faces per label (across block faces too).
// The second reads again only the blocks holding a component that may merge, labels them again the same
// way, relabels the components that merge and writes the blocks that changed.
//
// Inputs:  volume  dims (each ≥ 1), block size (each ≥ 1); the tiling is [b·block, min((b+1)·block, dims))
//                  per axis. read(begin, end, out): the labels of one whole block of the tiling, x fastest,
//                  out.size() = its voxel count, each value < classes; it may be called more than once per
//                  block per pass. write(begin, end, data): the new labels of one whole block, called only
//                  for blocks whose labels changed, after that block's last read of the pass (a later
//                  read of the block must return them). Both are called on the calling thread, one at a
//                  time, in block order; an exception they throw reaches the caller.
//          classes  1..255; min_voxels  components smaller than this merge; max_passes ≥ 0;
//          threads  blocks labelled at once (0, or more than TBB may use: every thread TBB may use);
//                   the result and the order of the callbacks do not depend on it.
// Output:  the report of merge_small_segments (components: of the first pass).
// Memory:  ~20 bytes a voxel of each of the `threads` blocks in flight; ~27 bytes per component that touches
//          an inner block face (its part in each block it crosses) and ~16 (up to 32 while the targets are
//          chosen) per such part and label it borders, in its block and across each of its block's faces;
//          ~9 bytes a voxel of the high faces of processed blocks that wait for their +x, +y, +z neighbour
//          (at most one xy plane of the volume, one nx × block-z strip and one block face); 9 bytes a block.
//          Nothing per voxel of the volume, nothing per component inside one block.
// Time:    each pass reads and labels every block once and the changing ones twice (about twice the
//          in-memory merge's work), plus sorting the face records of the joined components.
// Throws:  hewmesh::Error (InvalidInput) for dims or block < 1, classes outside 1..255, a label ≥ classes,
//          or a block of 2^31 voxels or more.
#pragma once
#include <hewmesh/segment/merge_segments.h>

#include <array>
#include <cstdint>
#include <functional>
#include <span>

namespace hewmesh::segment {

// A label volume (every voxel clustered) tiled into blocks [b*block, min((b+1)*block, dims)) per axis.
struct LabelBlocks {
  std::array<int64_t, 3> dims;   // x, y, z, each >= 1
  std::array<int64_t, 3> block;  // block size x, y, z, each >= 1
  // Reads the voxels [begin, end) (x, y, z; one whole block of the tiling) into out, x fastest; values < classes.
  std::function<void(const std::array<int64_t, 3>& begin, const std::array<int64_t, 3>& end, std::span<uint8_t> out)>
      read;
  // Writes one whole block [begin, end) of the tiling. Called only for blocks whose labels changed.
  std::function<void(const std::array<int64_t, 3>& begin, const std::array<int64_t, 3>& end,
                     std::span<const uint8_t> data)>
      write;
};

MergeSegmentsReport merge_small_segments_blocks(const LabelBlocks& volume, int classes, int64_t min_voxels,
                                                int max_passes = 4, int threads = 0);

}  // namespace hewmesh::segment
