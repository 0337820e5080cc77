// Reading and writing volumes: NIfTI-1/-2 (.nii, .nii.gz, .hdr/.img), NRRD (.nrrd, detached .nhdr),
// MetaImage (.mha, .mhd + data file), headerless raw (BrainWeb .rawb/.raws, .raw, optionally .gz) and
// OME-Zarr 0.4 / Zarr v2 stores (a folder ending in .zarr, or a group inside one: ome_zarr.h).
//
// One world frame for every format: voxel_to_world maps a voxel index (i,j,k) to millimetres in RAS+
// (x to the Right, y Anterior, z Superior), exactly as nibabel's `img.affine`. For NIfTI that is the sform
// when sform_code > 0, else the qform when qform_code > 0, else nibabel's fallback (pixdim scaling with x
// flipped, centred on the volume). NRRD and MetaImage store LPS+ (ITK's and Slicer's frame): their
// directions and origin are converted on reading (the x and y rows negated) and back on writing.
// A headerless raw file and a NRRD without a `space` field have no frame: they get the axis-aligned
// transform diag(spacing) with origin 0, read as RAS (nibabel's convention for a bare array), so a
// BrainWeb raw phantom lines up index for index with NIfTI volumes that carry an identity affine.
// Intensities are float in memory with NIfTI's scl_slope/scl_inter applied (read_volume_typed keeps the
// stored type instead). Every reader checks the file before allocating (dims >= 1, no 64-bit overflow,
// enough bytes for the header's dims, the memory the voxels need against ReadOptions::max_bytes; gzip data
// is inflated chunk by chunk into memory that grows with what actually arrives) and reports a
// bad file as one hewmesh::Error line naming the file and what was expected (InvalidInput, Io or
// Unsupported). Every writer writes a temporary beside the target and renames it on success (atomic_write.h).
#pragma once
#include <hewmesh/error.h>
#include <hewmesh/io/zarr_options.h>
#include <hewmesh/volume.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hewmesh::io {

// Headerless raw input: the dims, voxel type, byte order and spacing the file itself cannot tell.
struct RawOptions {
  std::optional<std::array<int64_t, 3>> dims;  // --dims NX,NY,NZ (x fastest)
  std::optional<DataType> type;                // --type (parse_raw_type); .rawb files default to uint8
  bool big_endian = false;                     // set by --type ...be
  std::array<double, 3> spacing{1, 1, 1};      // --spacing SX,SY,SZ in mm
};

struct ReadOptions {
  RawOptions raw;
  std::optional<int> volume_index;  // --volume K (0-based) picks one volume of a 4D file
  // NaN/Inf voxels are refused (with their count) unless this is set: segmentation and meshing need
  // finite intensities; `info` and `convert` set it to report or copy them.
  bool allow_nonfinite = false;
  // The most bytes a read may allocate for the voxels (4 per voxel for read_volume, the stored size for
  // read_volume_typed, 2 more for read_labels); unset: the machine's available memory (available_memory()).
  // A volume that needs more is refused before anything is allocated, with both sizes in the message.
  std::optional<uint64_t> max_bytes;
};

// Memory the system can give without swapping (MemAvailable of /proc/meminfo, else free physical pages).
uint64_t available_memory();

struct VolumeFileInfo {
  std::string format;        // "nifti1", "nifti2", "analyze", "nrrd", "metaimage", "raw", "ome-zarr 0.4", "zarr v2"
  DataType type = DataType::UInt8;  // stored voxel type
  bool big_endian = false;   // stored byte order
  std::string orientation;   // axis codes of voxel_to_world, e.g. "RAS", "LPS"
  std::string data_file;     // where the voxels are (the file itself, a .img, a detached data file, a Zarr array folder)
  bool compressed = false;   // gzip/zlib voxel data
  int64_t volumes = 1;       // number of 3D volumes in the file (4D files)
  int volume_index = 0;      // the one read
  double scl_slope = 1.0, scl_inter = 0.0;  // NIfTI scaling applied (1, 0 when none)
  int sform_code = 0, qform_code = 0;       // NIfTI only
  int64_t nonfinite = 0;     // NaN/Inf voxels found
  // Chunked stores (OME-Zarr, Zarr v2) only:
  std::array<int64_t, 3> chunks{0, 0, 0};       // voxels per chunk, x,y,z
  std::string compressor;                       // e.g. "blosc lz4 clevel 5 shuffle byte", "none"
  std::vector<std::array<int64_t, 3>> levels;   // dims of each resolution level, finest first
  std::vector<std::string> label_images;        // names listed under labels/
};

// How write_volume / write_labels write a .zarr store (ignored by the other formats).
struct WriteOptions {
  ZarrWriteOptions zarr;
};

// Reads any supported volume (format from the extension, else from the content). Throws Error.
Volume read_volume(const std::filesystem::path& file, const ReadOptions& opts = {}, VolumeFileInfo* info = nullptr);

// A volume with its voxels exactly as the file stores them: the stored type and values, in native byte
// order (NIfTI data with scl_slope/scl_inter comes as the scaled values in float64), for lossless
// conversion between formats.
struct TypedVolume {
  Grid grid;
  DataType type = DataType::UInt8;
  std::vector<unsigned char> bytes;  // grid.voxel_count() × size_of(type)
  double value(int64_t i) const;     // voxel i as a double (exact for every type)
};

// Reads any supported volume as read_volume does, keeping the stored voxel type. Throws Error.
TypedVolume read_volume_typed(const std::filesystem::path& file, const ReadOptions& opts = {},
                              VolumeFileInfo* info = nullptr);

// Writes by extension as write_volume, stored as `type` (default: v.type). Throws Error(InvalidInput)
// naming the file when a value does not fit `type` exactly (a float type takes every value, rounded).
// A .zarr store takes the values as float32 and stores them as `type` (exact up to 24-bit integers).
void write_volume(const TypedVolume& v, const std::filesystem::path& file, std::optional<DataType> type = {},
                  const WriteOptions& opts = {});

// Reads an integer-valued image as labels. Throws Error(InvalidInput) naming the file on non-integer,
// negative or > 65535 values (with the count and the first offending voxel).
LabelVolume read_labels(const std::filesystem::path& file, const ReadOptions& opts = {});

// Writes labels as NIfTI-1 (.nii or .nii.gz): uint8 if max <= 255, else uint16; the grid's transform as
// both sform and qform (codes from the grid, else scanner-anatomical), so viewers overlay it on its input.
// A .zarr path gets an OME-Zarr store with the labels under labels/<name> (write_ome_zarr_labels).
void write_labels(const LabelVolume& labels, const std::filesystem::path& file, const WriteOptions& opts = {});

// Writes a volume by extension: .nii, .nii.gz (NIfTI-1), .nrrd (attached, gzip), .nhdr (+ .raw.gz),
// .mha (attached, raw), .mhd (+ .zraw, zlib). The stored type is the volume's source_type when every
// value is exactly representable in it, else float32. A .zarr path gets an OME-Zarr image store with a
// pyramid (write_ome_zarr_image).
void write_volume(const Volume& v, const std::filesystem::path& file, const WriteOptions& opts = {});

// Parses a --type value into out.type/out.big_endian. Accepts uint8, int8, and for wider types the
// name with "le" or "be": uint16le, uint16be, int16le, int16be, uint32le/be, int32le/be, float32le/be,
// float64le/be (a name without le/be means little-endian). Throws Error(InvalidInput) listing these.
void parse_raw_type(std::string_view s, RawOptions& out);

// "NX,NY,NZ" (integers >= 1) and "SX,SY,SZ" (positive mm); throw Error(InvalidInput) naming the option.
std::array<int64_t, 3> parse_dims(std::string_view s);
std::array<double, 3> parse_spacing(std::string_view s);

// Axis codes (nibabel's aff2axcodes): for each voxel axis the RAS+ world direction it points to most,
// e.g. "RAS" for an identity transform, "LPS" for diag(-1,-1,1).
std::string orientation_codes(const Eigen::Matrix4d& voxel_to_world);

// Number of NaN/Inf voxels.
int64_t count_nonfinite(const Volume& v);

}  // namespace hewmesh::io
