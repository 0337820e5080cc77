// OME-Zarr (OME-NGFF 0.4) images on Zarr v2 arrays: multiscales metadata, label images, and the mapping
// of NGFF axes and coordinate transformations to a hewmesh Grid (https://ngff.openmicroscopy.org/0.4).
//
// Reading: an image group is a folder whose .zattrs holds "multiscales" (the first entry is used). Its axes
// must end with the space axes z, y, x (in that order; array axis order, slowest first), optionally
// preceded by time and/or channel axes, whose index product is the number of 3D volumes (picked with
// ReadOptions::volume_index as for a 4D NIfTI). Level k's voxel (i,j,k) is at
// world = index·scale + translation per axis (the dataset's transforms, then the multiscale's), converted
// to millimetres from the axis unit (nanometer 1e-6, micrometer 1e-3, millimeter 1, centimeter 10,
// meter 1000, and angstrom, inch, foot; a missing unit is taken as millimeter). NGFF 0.4 has no rotation
// and no world orientation: voxel_to_world is diag(spacing) plus translation, read as RAS like a bare
// array (volume_io.h), unless the group's .zattrs carries hewmesh's own "hewmesh": {"voxel_to_world"}
// (the full level-0 affine) and it agrees with the NGFF scale, in which case that affine is used.
// A bare Zarr v2 array (a folder with .zarray, 3 to 5 dims, the last three z, y, x) reads with 1 mm
// spacing and an identity transform.
//
// Writing: an image group with .zgroup, .zattrs (multiscales version 0.4, axes z,y,x of type space in
// millimeter, one scale and one translation per level), the levels as arrays "0", "1", ..., each
// halving every axis by 2×2×2 blocks (mean for images, rounded for integer types; mode for labels, ties
// to the smaller label), scale ×2 per level and translation moved to the block centre. Labels are written
// under labels/<name> with "image-label" metadata (one colour per label value present, 0 transparent)
// and listed in labels/.zattrs. A store folder is written beside its target under a temporary name and
// renamed into place when complete; an existing Zarr store at the target is replaced, any other existing
// folder is refused (Error Io).
//
// Errors: hewmesh::Error naming the store and key, as in zarr_store.h (missing or invalid .zattrs,
// multiscales or axes that are not OME-NGFF 0.4, an unknown unit, levels with mismatched dims).
#pragma once
#include <hewmesh/io/volume_io.h>
#include <hewmesh/io/zarr_options.h>
#include <hewmesh/io/zarr_store.h>
#include <hewmesh/volume.h>

#include <array>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace hewmesh::io {

struct OmeAxis {
  std::string name, type, unit;
};

struct OmeLevel {
  std::string path;                 // array path relative to the image group
  std::vector<double> scale;        // per axis, combined dataset and multiscale transforms, axis units
  std::vector<double> translation;  // per axis, axis units
};

// One opened image group (or bare array): metadata only, no voxels.
struct OmeImage {
  std::filesystem::path store;        // the .zarr folder
  std::string group;                  // the image group inside it ("" for the root, "labels/segmentation")
  bool bare_array = false;            // a plain Zarr array, no NGFF metadata
  std::string version;                // multiscales "version" ("0.4")
  std::string name;                   // multiscales "name"
  std::vector<OmeAxis> axes;          // array axis order
  std::vector<OmeLevel> levels;       // finest first
  std::vector<ZarrArray> arrays;      // one per level
  std::vector<std::string> labels;    // label images listed in <group>/labels/.zattrs
  bool image_label = false;           // the group has "image-label" metadata
  Eigen::Matrix4d hewmesh_affine = Eigen::Matrix4d::Zero();  // "hewmesh"/"voxel_to_world" when present
  int sform_code = 0, qform_code = 0;                         // from "hewmesh" when present

  int64_t volume_count() const;  // product of the non-space axes' lengths (1 for a 3D image)
  // Level `level`'s dims (x,y,z), spacing (mm) and voxel_to_world.
  Grid grid(int level) const;
};

// Opens the image group at <store>/<group> (or the bare array there). Throws Error as above.
OmeImage open_ome_zarr(const std::filesystem::path& store, const std::string& group = "");

// Level `level`, 3D volume `volume` (0 .. volume_count()−1), voxels [begin, end) in x,y,z, as float.
// The grid is the region's own: dims end − begin, voxel_to_world moved to voxel `begin`.
Volume read_ome_zarr_region(const OmeImage& image, int level, int64_t volume, const std::array<int64_t, 3>& begin,
                            const std::array<int64_t, 3>& end);

// A path names a store and a group when one of its components ends in ".zarr": "a/x.zarr/labels/seg" is
// store "a/x.zarr", group "labels/seg". False when no component does.
bool split_zarr_path(const std::filesystem::path& path, std::filesystem::path& store, std::string& group);

// read_volume for .zarr paths: the image at the path's group, level 0; with `labels`, the group's first
// label image when it lists any (read_labels). Fills info (format "ome-zarr 0.4" or "zarr v2").
Volume read_ome_zarr(const std::filesystem::path& path, const ReadOptions& opts, VolumeFileInfo& info, bool labels = false);

// read_labels for .zarr paths whose level-0 array (the group's first label image, as read_ome_zarr with
// labels) is 3D uint8 or uint16: the voxels straight into the LabelVolume (2 bytes per voxel; the float
// route holds 6 at its peak), after ReadOptions::max_bytes (default: the available memory) is checked
// against them. Returns false, reading nothing, for any other store (4D, other types), which then takes
// the float route with its value checks. Throws Error as read_ome_zarr does, and InvalidInput past the
// memory.
bool read_ome_zarr_labels_direct(const std::filesystem::path& path, const ReadOptions& opts, VolumeFileInfo& info,
                                 LabelVolume& out);

// Writes v as an OME-Zarr image store at `store` (stored type as write_volume chooses: the source type
// when every value fits, else float32), with a mean pyramid.
void write_ome_zarr_image(const Volume& v, const std::filesystem::path& store, const ZarrWriteOptions& opts = {});

// One chunk of an image being made by write_ome_zarr_image_blocks: the voxels [begin, end) (x, y, z,
// inside the grid) to store in data, voxel (x, y, z) at element (x − begin[0]) + stride[1]·(y − begin[1])
// + stride[2]·(z − begin[2]), as elements of the stored type in native byte order. data is the whole chunk,
// zeroed; an edge chunk's elements beyond `end` are padding and stay as they are.
struct VoxelBlock {
  std::array<int64_t, 3> begin, end;
  std::array<int64_t, 3> stride;  // {1, chunk x, chunk x · chunk y} elements
  std::span<std::byte> data;
};
using VoxelBlockFill = std::function<void(const VoxelBlock&)>;

// Writes an OME-Zarr image store of grid g, stored as `type`, whose voxels fill makes chunk by chunk, the
// chunks in parallel: each thread holds one chunk at a time and the volume is never whole in memory. The
// metadata, chunking, compressor and atomic replacement are write_ome_zarr_image's; the store has level 0
// only (opts.pyramid_levels is not used: the coarser levels would need the whole volume). fill is called
// from several threads at once; what it throws reaches the caller and nothing is left at `store`.
void write_ome_zarr_image_blocks(const Grid& g, DataType type, const VoxelBlockFill& fill, const std::filesystem::path& store,
                                 const ZarrWriteOptions& opts = {});

// Writes labels (uint8 when max <= 255, else uint16) under <store>/labels/<opts.label_name> with a mode
// pyramid. When `store` is an OME-Zarr image with the same level-0 dims, the label image is added to it
// (replacing one of the same name). Otherwise a new store is written whose root multiscales name the
// label arrays themselves (paths "labels/<name>/<k>"), so readers that open only the root image show the
// labels too, without a second copy of the voxels.
void write_ome_zarr_labels(const LabelVolume& labels, const std::filesystem::path& store,
                           const ZarrWriteOptions& opts = {});

// A label store made a block at a time, for label volumes that are never whole in memory. Level 0 is
// written in whole chunks (write_region) and may be read back (read_region) and rewritten; commit() then
// makes the coarser levels from level 0 chunk by chunk, writes the metadata and renames the store into
// place. The finished store is the one write_ome_zarr_labels writes for the same whole LabelVolume into a
// new store (the same arrays labels/<name>/<k>, .zarray, values, .zattrs and .zgroup files); it is never
// added to an existing image. The store is built in a temporary folder beside `store`, and nothing
// appears at `store` until commit(); a writer destroyed without commit() removes it. Errors are
// hewmesh::Error: InvalidInput for bad arguments, Io (naming the file) for the file system.
class OmeLabelWriter {
 public:
  // A new label store at `store` for grid g (dims >= 1, spacing, voxel_to_world, xform codes), stored as
  // `type` (DataType::UInt8 or UInt16), with opts' chunks, compressor, level, dimension_separator,
  // pyramid_levels and label_name. Level 0 starts as all 0 (chunks not written read as fill_value 0).
  // Throws InvalidInput for another type or bad options, Io when `store` exists and is not a Zarr store
  // (a folder without .zgroup or .zarray, or a file) or the temporary folder cannot be made.
  OmeLabelWriter(const Grid& g, DataType type, const std::filesystem::path& store, const ZarrWriteOptions& opts = {});
  ~OmeLabelWriter();  // without commit(): the temporary folder is removed (an attached writer: nothing)
  OmeLabelWriter(const OmeLabelWriter&) = delete;
  OmeLabelWriter& operator=(const OmeLabelWriter&) = delete;

  // A second writer on the level 0 of a store another writer (the owner, in this or another process on a
  // shared file system) is building: `temporary` is the owner's temporary() folder, g, type and opts the
  // owner's. It writes and reads level 0 like the owner (write_region, read_region: disjoint regions, whole
  // chunks, each chunk file replaced atomically); commit() throws InvalidInput, and destroying it removes
  // nothing: the owner alone commits or removes the store, after every attached writer is done with it.
  // Throws Io when the owner's level 0 cannot be read there, InvalidInput when its shape, chunks or type
  // differ from what g, type and opts make.
  static std::unique_ptr<OmeLabelWriter> attach(const std::filesystem::path& temporary, const Grid& g, DataType type,
                                                const ZarrWriteOptions& opts = {});
  // The folder the store is built in until commit() (beside `store`), for attach.
  const std::filesystem::path& temporary() const { return tmp_; }

  const Grid& grid() const { return grid_; }
  // Level 0's chunk shape, x, y, z (opts.chunks clamped to dims).
  std::array<int64_t, 3> chunks() const;

  // Level 0 voxels [begin, end) (x, y, z) from data, (end − begin) voxels, x fastest. begin must lie on
  // the chunk grid and each end on it or at dims, end > begin (whole chunks only), data.size() the box's
  // voxel count and, for UInt8, every value <= 255; InvalidInput otherwise, with nothing written. The
  // chunks are encoded and written in parallel, each atomically (a reader sees the old chunk or the new
  // one), replacing what a region written before held. Safe to call from several threads at once for
  // disjoint regions.
  void write_region(const std::array<int64_t, 3>& begin, const std::array<int64_t, 3>& end, std::span<const uint16_t> data);
  // Level 0 voxels [begin, end) (any box inside dims, x, y, z) into out ((end − begin) voxels, x fastest);
  // chunks never written read as 0. InvalidInput for a box outside dims or an out of another size.
  void read_region(const std::array<int64_t, 3>& begin, const std::array<int64_t, 3>& end, std::span<uint16_t> out) const;

  // Makes levels 1 .. pyramid_level_count(dims, opts.pyramid_levels) − 1, each the mode of 2×2×2 blocks
  // of the level before (ties to the smaller label), chunk by chunk in parallel, each chunk from the
  // region of the finer level it covers (a few chunks held per thread, never a whole level); collects
  // the label values present in level 0 for the image-label colours; writes the groups' metadata; and
  // renames the store into place (replacing an existing Zarr store there, or queued in the thread's open
  // OutputSet as write_ome_zarr_labels is). After commit(), whether it returned or threw, every call
  // throws InvalidInput; when it throws, the temporary folder is removed and `store` is as it was.
  void commit();

 private:
  struct Attached {};
  OmeLabelWriter(Attached, const std::filesystem::path& temporary, const Grid& g, DataType type, const ZarrWriteOptions& opts);
  void check_open(const char* what) const;
  Grid grid_;
  DataType type_;
  std::filesystem::path store_, tmp_;
  ZarrWriteOptions opts_;
  ZarrArray level0_;
  bool done_ = false;
  bool attached_ = false;  // attach(): never commits, never removes
};

}  // namespace hewmesh::io
