// OME-NGFF 0.4 writing: image groups with a pyramid, label images under labels/, the multiscales and
// image-label metadata, and the whole store written under a temporary name and renamed into place.
#include <hewmesh/error.h>
#include <hewmesh/io/atomic_write.h>
#include <hewmesh/io/ome_zarr.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

#include "byte_writer.h"
#include "formats.h"
#include "ome_zarr_write.h"
#include "zarr_pyramid.h"

namespace hewmesh::io {

namespace fs = std::filesystem;
using nlohmann::json;
using detail::check_zarr_write_options;
using detail::temporary_store;
using detail::write_zarr_group;
using detail::zarr_level_meta;

namespace {

std::string join(const std::string& group, const std::string& key) { return group.empty() ? key : group + "/" + key; }

void write_json(const fs::path& file, const json& j) {
  write_atomic(file, [&](std::ostream& out) { out << j.dump(4) << "\n"; });
}

}  // namespace

void detail::write_zarr_group(const fs::path& folder, const json& attrs) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (!fs::is_directory(folder)) fail(ErrorKind::Io, folder.string() + ": cannot create folder: " + ec.message());
  write_json(folder / ".zgroup", {{"zarr_format", 2}});
  if (!attrs.is_null()) write_json(folder / ".zattrs", attrs);
}

namespace {

json matrix_json(const Eigen::Matrix4d& m) {
  json rows = json::array();
  for (int i = 0; i < 4; ++i) rows.push_back({m(i, 0), m(i, 1), m(i, 2), m(i, 3)});
  return rows;
}

// multiscales[0] for `levels` levels of grid g0 at array paths <prefix><k>, axes z, y, x in millimeter.
// Level k: scale spacing·2^k, translation at the centre of level 0's first 2^k block.
json multiscales_json(const Grid& g0, int levels, const std::string& prefix, const std::string& name, const char* method) {
  json datasets = json::array();
  for (int k = 0; k < levels; ++k) {
    const double f = std::ldexp(1.0, k);
    const Eigen::Vector3d t = g0.voxel_to_world.block<3, 1>(0, 3);
    json scale = json::array(), translation = json::array();
    for (int a = 2; a >= 0; --a) {
      scale.push_back(g0.spacing[a] * f);
      translation.push_back(t[a] + 0.5 * (f - 1.0) * g0.spacing[a]);
    }
    datasets.push_back({{"path", prefix + std::to_string(k)},
                        {"coordinateTransformations",
                         {{{"type", "scale"}, {"scale", scale}}, {{"type", "translation"}, {"translation", translation}}}}});
  }
  json axes = json::array();
  for (const char* a : {"z", "y", "x"}) axes.push_back({{"name", a}, {"type", "space"}, {"unit", "millimeter"}});
  return json::array({{{"version", "0.4"},
                       {"name", name},
                       {"axes", axes},
                       {"datasets", datasets},
                       {"type", method},
                       {"metadata", {{"method", std::string("hewmesh 2x2x2 ") + method}, {"version", HEWMESH_VERSION}}}}});
}

json hewmesh_json(const Grid& g) {
  return {{"voxel_to_world", matrix_json(g.voxel_to_world)}, {"sform_code", g.sform_code}, {"qform_code", g.qform_code}};
}

}  // namespace

ZarrArrayMeta detail::zarr_level_meta(const Grid& g, DataType type, const ZarrWriteOptions& o) {
  ZarrArrayMeta m;
  m.shape = {g.dims[2], g.dims[1], g.dims[0]};
  m.chunks = {std::min(o.chunks[2], g.dims[2]), std::min(o.chunks[1], g.dims[1]), std::min(o.chunks[0], g.dims[0])};
  m.type = type;
  m.compressor = zarr_compressor(o.compressor, o.level);
  m.dimension_separator = o.dimension_separator;
  return m;
}

namespace {

// Writes one level whose chunks fill makes (in parallel) as array <store>/<path>.
void write_level_blocks(const fs::path& store, const std::string& path, const Grid& g, DataType type, const ZarrWriteOptions& o,
                        const VoxelBlockFill& fill) {
  const ZarrArray arr = ZarrArray::create(store, path, zarr_level_meta(g, type, o));
  const auto& c = arr.meta().chunks;  // z, y, x
  arr.write_all_chunks([&](std::span<const int64_t> chunk, std::span<std::byte> out) {
    const ZarrBox b = arr.chunk_box(chunk);  // z, y, x
    fill(VoxelBlock{{b.begin[2], b.begin[1], b.begin[0]}, {b.end[2], b.end[1], b.end[0]}, {1, c[2], c[2] * c[1]}, out});
  });
}

// Writes one level held in memory (x fastest, `in_type` elements) as array <store>/<path>.
void write_level(const fs::path& store, const std::string& path, const Grid& g, DataType in_type, const void* data,
                 DataType type, const ZarrWriteOptions& o) {
  const std::size_t in_item = size_of(in_type), out_item = size_of(type);
  write_level_blocks(store, path, g, type, o, [&](const VoxelBlock& b) {
    for (int64_t z = b.begin[2]; z < b.end[2]; ++z)
      for (int64_t y = b.begin[1]; y < b.end[1]; ++y) {
        const int64_t dst = (z - b.begin[2]) * b.stride[2] + (y - b.begin[1]) * b.stride[1];
        convert_elements(in_type, static_cast<const std::byte*>(data) + static_cast<std::size_t>(g.index(b.begin[0], y, z)) * in_item,
                         type, b.data.data() + static_cast<std::size_t>(dst) * out_item, static_cast<std::size_t>(b.end[0] - b.begin[0]));
      }
  });
}

}  // namespace

fs::path detail::temporary_store(const fs::path& target) {
  std::error_code ec;
  if (fs::exists(target, ec)) {
    if (!fs::is_directory(target, ec)) fail(ErrorKind::Io, target.string() + ": cannot write a Zarr store: a file of that name exists");
    if (!fs::exists(target / ".zgroup", ec) && !fs::exists(target / ".zarray", ec))
      fail(ErrorKind::Io, target.string() + ": cannot write a Zarr store: the folder exists and is not a Zarr store (no .zgroup or .zarray); "
                                            "remove it or choose another name");
  }
  fs::path tmp = make_temporary(target.parent_path() / (target.filename().string() + ".store"));
  if (!fs::create_directory(tmp, ec)) {
    discard_temporary(tmp);
    fail(ErrorKind::Io, target.string() + ": cannot create " + tmp.string() + ": " + ec.message());
  }
  return tmp;
}

namespace {

// Builds a store with build(folder) in a temporary folder and puts it at `target` (with the thread's
// open OutputSet, when there is one, so that a command's store and its other files land together).
template <class Build>
void write_store(const fs::path& target, Build&& build) {
  const fs::path tmp = temporary_store(target);
  try {
    {
      OutputSet chunks(OutputSet::Mode::Independent);  // in place in the folder before it is committed
      build(tmp);
      chunks.commit();
    }
    commit_folder(tmp, target);
  } catch (...) {
    discard_temporary(tmp);
    throw;
  }
}

int levels_for(const Grid& g, const ZarrWriteOptions& o) { return pyramid_level_count(g.dims, o.pyramid_levels); }

}  // namespace

void detail::check_zarr_write_options(const ZarrWriteOptions& o, const fs::path& store) {
  for (int64_t c : o.chunks)
    if (c < 1) fail(ErrorKind::InvalidInput, store.string() + ": chunk sizes must be >= 1");
  if (o.dimension_separator != '.' && o.dimension_separator != '/')
    fail(ErrorKind::InvalidInput, store.string() + ": dimension separator must be '.' or '/'");
  if (o.label_name.empty() || o.label_name.find('/') != std::string::npos || o.label_name[0] == '.')
    fail(ErrorKind::InvalidInput, store.string() + ": label name '" + o.label_name + "' must be a plain folder name");
}

void write_ome_zarr_image(const Volume& v, const fs::path& store, const ZarrWriteOptions& o) {
  check_zarr_write_options(o, store);
  const DataType type = detail::source_of(v).type;
  const bool integer = type != DataType::Float32 && type != DataType::Float64;
  const int levels = levels_for(v.grid, o);
  write_store(store, [&](const fs::path& tmp) {
    json attrs = {{"multiscales", multiscales_json(v.grid, levels, "", store.stem().string(), "mean")},
                  {"hewmesh", hewmesh_json(v.grid)}};
    write_zarr_group(tmp, attrs);
    write_level(tmp, "0", v.grid, DataType::Float32, v.data.data(), type, o);
    Volume level;
    const Volume* fine = &v;
    for (int k = 1; k < levels; ++k) {
      level = detail::downsample_mean(*fine, integer);
      write_level(tmp, std::to_string(k), level.grid, DataType::Float32, level.data.data(), type, o);
      fine = &level;
    }
  });
}

void write_ome_zarr_image_blocks(const Grid& g, DataType type, const VoxelBlockFill& fill, const fs::path& store, const ZarrWriteOptions& o) {
  check_zarr_write_options(o, store);
  write_store(store, [&](const fs::path& tmp) {
    write_zarr_group(tmp, {{"multiscales", multiscales_json(g, 1, "", store.stem().string(), "mean")}, {"hewmesh", hewmesh_json(g)}});
    write_level_blocks(tmp, "0", g, type, o, fill);
  });
}

namespace {

// image-label colours: one per label value present (at most 256 listed), background transparent.
json label_colors(const std::vector<bool>& present) {
  static const int palette[][3] = {{230, 25, 75},  {60, 180, 75},  {255, 225, 25}, {0, 130, 200}, {245, 130, 48},
                                   {145, 30, 180}, {70, 240, 240}, {240, 50, 230}, {210, 245, 60}, {250, 190, 212},
                                   {0, 128, 128},  {220, 190, 255}};
  json colors = json::array();
  int listed = 0;
  for (int value = 0; value < 65536 && listed < 256; ++value) {
    if (!present[static_cast<std::size_t>(value)]) continue;
    ++listed;
    if (value == 0) {
      colors.push_back({{"label-value", 0}, {"rgba", {0, 0, 0, 0}}});
      continue;
    }
    const int* c = palette[(value - 1) % 12];
    colors.push_back({{"label-value", value}, {"rgba", {c[0], c[1], c[2], 255}}});
  }
  return colors;
}

}  // namespace

json detail::label_group_attrs(const Grid& g, int levels, const ZarrWriteOptions& o, const std::vector<bool>& present) {
  return {{"multiscales", multiscales_json(g, levels, "", o.label_name, "mode")},
          {"image-label", {{"version", "0.4"}, {"colors", label_colors(present)}, {"source", {{"image", "../../"}}}}},
          {"hewmesh", hewmesh_json(g)}};
}

void detail::write_label_store_groups(const fs::path& store, const Grid& g, int levels, const ZarrWriteOptions& o) {
  const std::string group = "labels/" + o.label_name;
  write_zarr_group(store, {{"multiscales", multiscales_json(g, levels, group + "/", o.label_name, "mode")}, {"hewmesh", hewmesh_json(g)}});
  write_zarr_group(store / "labels", {{"labels", {o.label_name}}});
}

namespace {

// The label image group <folder> (its .zgroup, .zattrs and levels), levels at paths "0", "1", ...
void write_label_group(const fs::path& store, const std::string& group, const LabelVolume& l, const ZarrWriteOptions& o,
                       int levels) {
  const DataType type = detail::source_of(l).type;
  std::vector<bool> present(65536, false);
  for (uint16_t x : l.data) present[x] = true;
  write_zarr_group(store / group, detail::label_group_attrs(l.grid, levels, o, present));
  write_level(store, join(group, "0"), l.grid, DataType::UInt16, l.data.data(), type, o);
  LabelVolume level;
  const LabelVolume* fine = &l;
  for (int k = 1; k < levels; ++k) {
    level = detail::downsample_mode(*fine);
    write_level(store, join(group, std::to_string(k)), level.grid, DataType::UInt16, level.data.data(), type, o);
    fine = &level;
  }
}

// True if `store` holds an OME-Zarr image (not one written for labels alone) with level-0 dims `dims`.
bool is_image_for(const fs::path& store, const std::array<int64_t, 3>& dims) {
  std::error_code ec;
  if (!fs::exists(store / ".zattrs", ec)) return false;
  try {
    const OmeImage img = open_ome_zarr(store);
    return !img.bare_array && img.grid(0).dims == dims && !img.levels[0].path.starts_with("labels/");
  } catch (const Error&) {
    return false;
  }
}

void add_labels_to_image(const LabelVolume& l, const fs::path& store, const ZarrWriteOptions& o, int levels) {
  const OmeImage img = open_ome_zarr(store);
  std::vector<std::string> names = img.labels;
  if (std::find(names.begin(), names.end(), o.label_name) == names.end()) names.push_back(o.label_name);
  std::error_code ec;
  if (!fs::is_directory(store / "labels", ec)) {  // the whole labels group is new: built aside, then put in
    write_store(store / "labels", [&](const fs::path& tmp) {
      write_zarr_group(tmp, {{"labels", names}});
      write_label_group(tmp, o.label_name, l, o, levels);
    });
    return;
  }
  write_store(store / "labels" / o.label_name, [&](const fs::path& tmp) {
    write_label_group(tmp.parent_path(), tmp.filename().string(), l, o, levels);
  });
  write_zarr_group(store / "labels", {{"labels", names}});
}

}  // namespace

void write_ome_zarr_labels(const LabelVolume& l, const fs::path& store, const ZarrWriteOptions& o) {
  check_zarr_write_options(o, store);
  const int levels = levels_for(l.grid, o);
  if (is_image_for(store, l.grid.dims)) {
    add_labels_to_image(l, store, o, levels);
    return;
  }
  write_store(store, [&](const fs::path& tmp) {
    detail::write_label_store_groups(tmp, l.grid, levels, o);
    write_label_group(tmp, "labels/" + o.label_name, l, o, levels);
  });
}

}  // namespace hewmesh::io
