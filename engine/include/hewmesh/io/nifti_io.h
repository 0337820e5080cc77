// Writing NIfTI with explicit choices (version, one or two files, stored type). read_volume/write_volume
// (volume_io.h) cover the usual cases; this is for callers and tests that need NIfTI-2 or .hdr/.img pairs.
// The grid's voxel_to_world is written as the sform and, as nearly as a rigid+scale quaternion allows, the
// qform; codes come from the grid (sform_code/qform_code), else 1 (scanner-anatomical).
#pragma once
#include <hewmesh/io/volume_io.h>
#include <hewmesh/volume.h>

#include <filesystem>
#include <optional>

namespace hewmesh::io {

struct NiftiWriteOptions {
  int version = 1;                  // 1: NIfTI-1 (348-byte header), 2: NIfTI-2 (540-byte header)
  std::optional<DataType> type;     // stored type (values must fit it exactly); default as write_volume
};

// file: .nii or .nii.gz (one file), or .hdr / .hdr.gz (header + .img / .img.gz data file). Atomic.
void write_nifti(const Volume& v, const std::filesystem::path& file, const NiftiWriteOptions& opts = {});
void write_nifti(const LabelVolume& v, const std::filesystem::path& file, const NiftiWriteOptions& opts = {});
void write_nifti(const TypedVolume& v, const std::filesystem::path& file, const NiftiWriteOptions& opts = {});

}  // namespace hewmesh::io
