// Internal to engine/io: the pieces of an OME-Zarr store that write_ome_zarr_labels (ome_zarr_write.cpp)
// and OmeLabelWriter (ome_zarr_label_writer.cpp) both write, so that a store made either way is the same:
// the option checks, the temporary folder a store is built in, each level's .zarray, the groups and their
// multiscales, image-label and hewmesh attributes.
#pragma once
#include <hewmesh/io/zarr_options.h>
#include <hewmesh/io/zarr_store.h>
#include <hewmesh/volume.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace hewmesh::io::detail {

// Throws InvalidInput (naming `store`) for chunk sizes below 1, a separator other than '.' or '/', or a
// label name that is not a plain folder name.
void check_zarr_write_options(const ZarrWriteOptions& o, const std::filesystem::path& store);

// A new empty folder beside `target` to build a store in (registered as a temporary), after checking
// that `target` may be replaced: absent or a Zarr store (a folder with .zgroup or .zarray). Throws Io.
std::filesystem::path temporary_store(const std::filesystem::path& target);

// The .zarray of one level of grid g: shape and chunks in Zarr order (z, y, x), chunks clamped to dims.
ZarrArrayMeta zarr_level_meta(const Grid& g, DataType type, const ZarrWriteOptions& o);

// Writes <folder>/.zgroup and, unless attrs is null, <folder>/.zattrs (creating the folder).
void write_zarr_group(const std::filesystem::path& folder, const nlohmann::json& attrs);

// The .zattrs of a label image group of `levels` levels of grid g (paths "0", "1", ...): multiscales,
// image-label with one colour per value v where present[v] (65536 entries; at most 256 listed) and
// hewmesh's voxel_to_world.
nlohmann::json label_group_attrs(const Grid& g, int levels, const ZarrWriteOptions& o, const std::vector<bool>& present);

// The groups of a new store holding only a label image: the root (whose multiscales name the label
// arrays labels/<name>/<k>) and labels/ listing it; the label group itself is written by the caller.
void write_label_store_groups(const std::filesystem::path& store, const Grid& g, int levels, const ZarrWriteOptions& o);

}  // namespace hewmesh::io::detail
