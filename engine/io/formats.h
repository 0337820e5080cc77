// Internal to engine/io: one reader (and writer) per file format, dispatched by volume_io.cpp.
#pragma once
#include <hewmesh/io/volume_io.h>

#include "byte_reader.h"
#include "byte_writer.h"

namespace hewmesh::io::detail {

// Each reader returns the grid and appends the voxels of the chosen volume to `out` (see VoxelSink),
// after start_voxels.
Grid read_nifti(const std::filesystem::path& file, const ReadOptions& opts, VolumeFileInfo& info, VoxelSink& out);
Grid read_nrrd(const std::filesystem::path& file, const ReadOptions& opts, VolumeFileInfo& info, VoxelSink& out);
Grid read_metaimage(const std::filesystem::path& file, const ReadOptions& opts, VolumeFileInfo& info, VoxelSink& out);
Grid read_raw(const std::filesystem::path& file, const ReadOptions& opts, VolumeFileInfo& info, VoxelSink& out);

// Checks the memory the voxels of `g` need in `out` (floats, or `stored` values for a typed sink) against
// opts.max_bytes (default available_memory()) and reserves it; throws InvalidInput naming `file`, the
// size, the dims and the limit otherwise.
void start_voxels(VoxelSink& out, const std::string& file, const Grid& g, DataType stored, const ReadOptions& opts);
// The same check for `bytes` more (what), given `held` bytes already in use.
void check_memory(const std::string& file, const std::array<int64_t, 3>& dims, uint64_t bytes, uint64_t held,
                  const std::string& what, const ReadOptions& opts);

void write_nrrd(const VoxelSource& src, const std::filesystem::path& file);
void write_metaimage(const VoxelSource& src, const std::filesystem::path& file);

// Common checks once a reader knows the layout: dims >= 1 and the 3x3 part of the transform invertible.
void check_geometry(const std::string& file, const Grid& g);
// Lengths of the three columns of the 3x3 part.
std::array<double, 3> column_lengths(const Eigen::Matrix4d& m);

// The volume index to read from a file holding `volumes` 3D volumes; throws InvalidInput if ambiguous.
int pick_volume(const std::string& file, int64_t volumes, const ReadOptions& opts);

// LPS+ (NRRD, MetaImage) <-> RAS+ (hewmesh): negates the x and y rows. Its own inverse.
Eigen::Matrix4d flip_lps_ras(const Eigen::Matrix4d& m);

}  // namespace hewmesh::io::detail
