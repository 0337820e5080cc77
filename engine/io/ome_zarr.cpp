// OME-NGFF 0.4 reading: multiscales metadata, axes and units, coordinate transformations to a Grid, label
// image lists, and reading a level (or a region of it) as a Volume.
#include <hewmesh/error.h>
#include <hewmesh/io/ome_zarr.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "byte_reader.h"
#include "formats.h"
#include "text_header.h"

namespace hewmesh::io {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

[[noreturn]] void bad(const std::string& where, const std::string& what) { fail(ErrorKind::InvalidInput, where + ": " + what); }

std::string join(const std::string& group, const std::string& key) {
  return group.empty() ? key : key.empty() ? group : group + "/" + key;
}

std::string where_of(const fs::path& store, const std::string& key) { return store.string() + ": " + key; }

// The parsed .zattrs of a group, or nullopt-like null json when it does not exist.
json read_attrs(const fs::path& store, const std::string& group, bool required) {
  const std::string key = join(group, ".zattrs");
  const fs::path file = store / key;
  std::error_code ec;
  if (!fs::exists(file, ec)) {
    if (required)
      fail(ErrorKind::Io, where_of(store, key) + ": missing (not an OME-Zarr image: no .zattrs with multiscales and no .zarray)");
    return nullptr;
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(ErrorKind::Io, where_of(store, key) + ": cannot read");
  std::stringstream ss;
  ss << in.rdbuf();
  json j = json::parse(ss.str(), nullptr, false);
  if (j.is_discarded()) bad(where_of(store, key), "not valid JSON");
  if (!j.is_object()) bad(where_of(store, key), "expected a JSON object");
  return j;
}

std::vector<double> number_list(const json& j, std::size_t n, const std::string& where, const char* what) {
  if (!j.is_array() || j.size() != n) bad(where, std::string(what) + " must be a list of " + std::to_string(n) + " numbers");
  std::vector<double> v;
  for (const auto& e : j) {
    if (!e.is_number() || !std::isfinite(e.get<double>())) bad(where, std::string(what) + " has " + e.dump() + "; expected finite numbers");
    v.push_back(e.get<double>());
  }
  return v;
}

// Applies a coordinateTransformations list to (scale, translation): world = index·scale + translation.
void apply_transforms(const json& list, std::vector<double>& scale, std::vector<double>& translation, const std::string& where) {
  if (list.is_null()) return;
  if (!list.is_array()) bad(where, "\"coordinateTransformations\" must be a list");
  for (const auto& t : list) {
    const std::string type = t.is_object() && t.contains("type") && t["type"].is_string() ? t["type"].get<std::string>() : "";
    if (type == "identity") continue;
    if (t.contains("path")) fail(ErrorKind::Unsupported, where + ": coordinate transformations stored in arrays (\"path\") are not supported");
    if (type == "scale") {
      auto s = number_list(t.value("scale", json()), scale.size(), where, "\"scale\"");
      for (std::size_t a = 0; a < s.size(); ++a) {
        if (!(s[a] > 0)) bad(where, "\"scale\" " + t["scale"].dump() + "; expected positive numbers");
        scale[a] *= s[a];
        translation[a] *= s[a];
      }
    } else if (type == "translation") {
      auto s = number_list(t.value("translation", json()), scale.size(), where, "\"translation\"");
      for (std::size_t a = 0; a < s.size(); ++a) translation[a] += s[a];
    } else {
      fail(ErrorKind::Unsupported, where + ": coordinate transformation " + t.dump() + "; expected scale, translation or identity");
    }
  }
}

std::vector<OmeAxis> parse_axes(const json& ms, std::size_t ndim, const std::string& where) {
  std::vector<OmeAxis> axes;
  auto it = ms.find("axes");
  if (it == ms.end()) {  // NGFF 0.1/0.2: the 5D order t, c, z, y, x, trailing part
    static const char* names[] = {"t", "c", "z", "y", "x"};
    if (ndim < 3 || ndim > 5) bad(where, "no \"axes\" and " + std::to_string(ndim) + " array dims; expected 3 to 5");
    for (std::size_t a = 5 - ndim; a < 5; ++a) axes.push_back({names[a], a < 2 ? (a == 0 ? "time" : "channel") : "space", ""});
    return axes;
  }
  if (!it->is_array()) bad(where, "\"axes\" must be a list");
  for (const auto& a : *it) {
    if (a.is_string()) axes.push_back({a.get<std::string>(), "", ""});  // NGFF 0.3
    else if (a.is_object() && a.contains("name") && a["name"].is_string())
      axes.push_back({a["name"].get<std::string>(), a.value("type", json("")).is_string() ? a.value("type", std::string()) : "",
                      a.value("unit", json("")).is_string() ? a.value("unit", std::string()) : ""});
    else bad(where, "axis " + a.dump() + " has no string \"name\"");
  }
  const std::size_t n = axes.size();
  if (n < 3 || axes[n - 3].name != "z" || axes[n - 2].name != "y" || axes[n - 1].name != "x")
    fail(ErrorKind::Unsupported, where + ": axes " + it->dump() + "; expected the space axes z, y, x last");
  for (std::size_t a = 0; a + 3 < n; ++a)
    if (axes[a].type == "space")
      fail(ErrorKind::Unsupported, where + ": a fourth space axis '" + axes[a].name + "'; expected 3D images (z, y, x)");
  return axes;
}

double unit_to_mm(const std::string& unit, const std::string& where) {
  struct Unit {
    const char* name;
    double mm;
  };
  static const Unit units[] = {{"", 1},           {"millimeter", 1}, {"micrometer", 1e-3}, {"nanometer", 1e-6},
                               {"picometer", 1e-9}, {"angstrom", 1e-7}, {"centimeter", 10},  {"decimeter", 100},
                               {"meter", 1000},    {"inch", 25.4},    {"foot", 304.8}};
  for (const auto& u : units)
    if (unit == u.name) return u.mm;
  fail(ErrorKind::Unsupported, where + ": space unit '" + unit + "' is not supported; expected nanometer, micrometer, "
                                       "millimeter, centimeter or meter (or angstrom, picometer, decimeter, inch, foot)");
}

void parse_hewmesh(const json& attrs, OmeImage& img) {
  auto h = attrs.find("hewmesh");
  if (h == attrs.end() || !h->is_object()) return;
  auto m = h->find("voxel_to_world");
  if (m == h->end() || !m->is_array() || m->size() != 4) return;
  Eigen::Matrix4d a;
  for (int i = 0; i < 4; ++i) {
    const json& row = (*m)[static_cast<std::size_t>(i)];
    if (!row.is_array() || row.size() != 4) return;
    for (int j = 0; j < 4; ++j) {
      if (!row[static_cast<std::size_t>(j)].is_number()) return;
      a(i, j) = row[static_cast<std::size_t>(j)].get<double>();
    }
  }
  if (!a.allFinite()) return;
  img.hewmesh_affine = a;
  img.sform_code = h->value("sform_code", json(0)).is_number_integer() ? h->value("sform_code", 0) : 0;
  img.qform_code = h->value("qform_code", json(0)).is_number_integer() ? h->value("qform_code", 0) : 0;
}

void parse_multiscales(const json& attrs, OmeImage& img, const std::string& where) {
  auto it = attrs.find("multiscales");
  if (it == attrs.end()) fail(ErrorKind::Io, where + ": no \"multiscales\" (not an OME-Zarr image and no .zarray)");
  if (!it->is_array() || it->empty() || !(*it)[0].is_object()) bad(where, "\"multiscales\" must be a non-empty list of objects");
  const json& ms = (*it)[0];
  img.version = ms.value("version", json("")).is_string() ? ms.value("version", std::string()) : "";
  img.name = ms.value("name", json("")).is_string() ? ms.value("name", std::string()) : "";
  auto ds = ms.find("datasets");
  if (ds == ms.end() || !ds->is_array() || ds->empty()) bad(where, "multiscales has no \"datasets\"");
  for (const auto& d : *ds) {
    if (!d.is_object() || !d.contains("path") || !d["path"].is_string() || d["path"].get<std::string>().empty())
      bad(where, "dataset " + d.dump() + " has no string \"path\"");
    const std::string path = d["path"].get<std::string>();
    if (path.find("..") != std::string::npos || path[0] == '/') bad(where, "dataset path '" + path + "' leaves the group");
    img.arrays.push_back(ZarrArray::open(img.store, join(img.group, path)));
    const std::size_t ndim = img.arrays.back().meta().shape.size();
    if (img.axes.empty()) img.axes = parse_axes(ms, ndim, where);
    if (ndim != img.axes.size())
      bad(where_of(img.store, join(img.group, path)), std::to_string(ndim) + " dims, but multiscales has " +
                                                         std::to_string(img.axes.size()) + " axes");
    OmeLevel level{path, std::vector<double>(ndim, 1.0), std::vector<double>(ndim, 0.0)};
    apply_transforms(d.value("coordinateTransformations", json()), level.scale, level.translation, where);
    apply_transforms(ms.value("coordinateTransformations", json()), level.scale, level.translation, where);
    img.levels.push_back(std::move(level));
  }
}

// A chunked store may leave chunks out, so its size says nothing of its dims: refuse a volume that could
// not be held in memory as float before allocating it.
void check_fits_memory(const std::string& display, const std::array<int64_t, 3>& dims, uint64_t bytes) {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return;
  const uint64_t memory = static_cast<uint64_t>(pages) * static_cast<uint64_t>(page);
  if (bytes > memory)
    fail(ErrorKind::InvalidInput, display + ": " + detail::dims_string(dims) + " voxels need " + std::to_string(bytes >> 20) +
                                      " MiB as float, more than this machine's " + std::to_string(memory >> 20) + " MiB of memory");
}

}  // namespace

int64_t OmeImage::volume_count() const {
  int64_t n = 1;
  const auto& shape = arrays.at(0).meta().shape;
  for (std::size_t a = 0; a + 3 < shape.size(); ++a) n *= shape[a];
  return n;
}

Grid OmeImage::grid(int level) const {
  const auto& shape = arrays.at(static_cast<std::size_t>(level)).meta().shape;
  const std::size_t n = shape.size();
  const OmeLevel& lv = levels[static_cast<std::size_t>(level)];
  const OmeLevel& l0 = levels[0];
  Grid g;
  std::array<double, 3> mm{};
  for (int a = 0; a < 3; ++a) {
    const std::size_t axis = n - 1 - static_cast<std::size_t>(a);  // x, y, z are the last, second-last, third-last
    g.dims[a] = shape[axis];
    mm[a] = unit_to_mm(axes[axis].unit, where_of(store, join(group, ".zattrs")));
    g.voxel_to_world(a, a) = lv.scale[axis] * mm[a];
    g.voxel_to_world(a, 3) = lv.translation[axis] * mm[a];
  }
  const Eigen::Matrix3d a0 = hewmesh_affine.block<3, 3>(0, 0);
  bool use_affine = hewmesh_affine(3, 3) == 1.0;
  for (int a = 0; a < 3 && use_affine; ++a) {
    const double s0 = l0.scale[n - 1 - static_cast<std::size_t>(a)] * mm[a];
    use_affine = std::abs(a0.col(a).norm() - s0) <= 1e-6 * s0;
  }
  if (use_affine) {  // level index -> level-0 index -> world
    Eigen::Matrix4d to_fine = Eigen::Matrix4d::Identity();
    for (int a = 0; a < 3; ++a) {
      const std::size_t axis = n - 1 - static_cast<std::size_t>(a);
      to_fine(a, a) = lv.scale[axis] / l0.scale[axis];
      to_fine(a, 3) = (lv.translation[axis] - l0.translation[axis]) / l0.scale[axis];
    }
    g.voxel_to_world = hewmesh_affine * to_fine;
    g.sform_code = sform_code;
    g.qform_code = qform_code;
  }
  g.spacing = detail::column_lengths(g.voxel_to_world);
  return g;
}

OmeImage open_ome_zarr(const fs::path& store, const std::string& group) {
  OmeImage img;
  img.store = store;
  img.group = group;
  std::error_code ec;
  if (!fs::is_directory(store, ec)) fail(ErrorKind::Io, store.string() + ": no such Zarr store (expected a folder)");
  if (fs::exists(store / join(group, ".zarray"), ec)) {
    img.bare_array = true;
    img.arrays.push_back(ZarrArray::open(store, group));
    const std::size_t n = img.arrays[0].meta().shape.size();
    if (n < 3 || n > 5)
      fail(ErrorKind::Unsupported, img.arrays[0].where(".zarray") + ": " + std::to_string(n) + " dims; expected 3 to 5 (z, y, x last)");
    static const char* names[] = {"t", "c"};  // the leading axes of a bare 4D or 5D array: volumes
    for (std::size_t a = 0; a < n; ++a) img.axes.push_back({a + 3 < n ? names[a + 5 - n] : std::string(1, "zyx"[a + 3 - n]), "", ""});
    img.levels.push_back({"", std::vector<double>(n, 1.0), std::vector<double>(n, 0.0)});
    return img;
  }
  const json attrs = read_attrs(store, group, true);
  parse_multiscales(attrs, img, where_of(store, join(group, ".zattrs")));
  parse_hewmesh(attrs, img);
  img.image_label = attrs.contains("image-label");
  const json labels = read_attrs(store, join(group, "labels"), false);
  if (labels.is_object() && labels.contains("labels")) {
    const std::string where = where_of(store, join(group, "labels/.zattrs"));
    if (!labels["labels"].is_array()) bad(where, "\"labels\" must be a list of names");
    for (const auto& n : labels["labels"]) {
      if (!n.is_string() || n.get<std::string>().empty() || n.get<std::string>().find("..") != std::string::npos)
        bad(where, "label name " + n.dump() + "; expected a folder name");
      img.labels.push_back(n.get<std::string>());
    }
  }
  for (int l = 0; l < static_cast<int>(img.levels.size()); ++l) img.grid(l);  // units checked here, once
  return img;
}

Volume read_ome_zarr_region(const OmeImage& image, int level, int64_t volume, const std::array<int64_t, 3>& begin,
                            const std::array<int64_t, 3>& end) {
  const ZarrArray& arr = image.arrays.at(static_cast<std::size_t>(level));
  const auto& shape = arr.meta().shape;
  const std::size_t n = shape.size();
  ZarrBox box{std::vector<int64_t>(n), std::vector<int64_t>(n)};
  int64_t rest = volume;
  for (std::size_t a = n - 3; a-- > 0;) {
    box.begin[a] = rest % shape[a];
    box.end[a] = box.begin[a] + 1;
    rest /= shape[a];
  }
  const Grid full = image.grid(level);
  for (int a = 0; a < 3; ++a) {
    const std::size_t axis = n - 1 - static_cast<std::size_t>(a);
    if (begin[a] < 0 || begin[a] >= end[a] || end[a] > full.dims[a])
      fail(ErrorKind::InvalidInput, arr.where("") + ": region " + detail::dims_string(begin) + " .. " + detail::dims_string(end) +
                                        " is outside the level's " + detail::dims_string(full.dims) + " voxels");
    box.begin[axis] = begin[a];
    box.end[axis] = end[a];
  }
  Grid g = full;
  g.dims = {end[0] - begin[0], end[1] - begin[1], end[2] - begin[2]};
  g.voxel_to_world.block<3, 1>(0, 3) = full.to_world(static_cast<double>(begin[0]), static_cast<double>(begin[1]),
                                                     static_cast<double>(begin[2]));
  Volume v(g);
  v.source_type = arr.meta().type;
  arr.read_region(box, DataType::Float32, v.data.data());
  return v;
}

bool split_zarr_path(const fs::path& path, fs::path& store, std::string& group) {
  fs::path prefix;
  bool found = false;
  group.clear();
  for (const auto& part : path) {
    const std::string s = part.string();
    if (found) {
      if (!s.empty() && s != "/" && s != ".") group = join(group, s);
      continue;
    }
    prefix /= part;
    if (detail::to_lower(s).ends_with(".zarr")) found = true;
  }
  if (found) store = prefix;
  return found;
}

namespace {

// The image (or, with labels, its first label image) a read of `path` takes.
OmeImage image_to_read(const fs::path& path, bool labels) {
  fs::path store = path;
  std::string group;
  split_zarr_path(path, store, group);
  OmeImage img = open_ome_zarr(store, group);
  if (labels && !img.labels.empty()) img = open_ome_zarr(store, join(group, "labels/" + img.labels[0]));
  return img;
}

void fill_info(const OmeImage& img, int volume, const Grid& g, VolumeFileInfo& info) {
  const ZarrArrayMeta& m = img.arrays[0].meta();
  info.format = img.bare_array ? "zarr v2" : "ome-zarr " + (img.version.empty() ? std::string("?") : img.version);
  info.type = m.type;
  info.big_endian = m.big_endian;
  info.data_file = img.arrays[0].folder().string();
  info.compressed = !m.compressor.id.empty();
  info.volumes = img.volume_count();
  info.volume_index = volume;
  info.sform_code = g.sform_code;
  info.qform_code = g.qform_code;
  const std::size_t n = m.chunks.size();
  info.chunks = {m.chunks[n - 1], m.chunks[n - 2], m.chunks[n - 3]};
  info.compressor = describe(m.compressor);
  for (int l = 0; l < static_cast<int>(img.arrays.size()); ++l) info.levels.push_back(img.grid(l).dims);
  info.label_images = img.labels;
}

}  // namespace

Volume read_ome_zarr(const fs::path& path, const ReadOptions& opts, VolumeFileInfo& info, bool labels) {
  const OmeImage img = image_to_read(path, labels);
  const std::string display = path.string();
  const int volume = detail::pick_volume(display, img.volume_count(), opts);
  const Grid g = img.grid(0);
  detail::check_geometry(display, g);
  check_fits_memory(display, g.dims, detail::checked_byte_count(display, g.dims, 1, DataType::Float32));
  Volume v = read_ome_zarr_region(img, 0, volume, {0, 0, 0}, g.dims);
  fill_info(img, volume, g, info);
  return v;
}

bool read_ome_zarr_labels_direct(const fs::path& path, const ReadOptions& opts, VolumeFileInfo& info, LabelVolume& out) {
  const OmeImage img = image_to_read(path, true);
  const ZarrArrayMeta& m = img.arrays[0].meta();
  if (m.shape.size() != 3 || (m.type != DataType::UInt8 && m.type != DataType::UInt16)) return false;
  const std::string display = path.string();
  detail::pick_volume(display, img.volume_count(), opts);  // a --volume past the one volume is refused as on the float route
  const Grid g = img.grid(0);
  detail::check_geometry(display, g);
  const uint64_t bytes = detail::checked_byte_count(display, g.dims, 1, DataType::UInt16);
  const uint64_t limit = opts.max_bytes ? *opts.max_bytes : available_memory();
  if (bytes > limit)
    fail(ErrorKind::InvalidInput, fmt::format("{}: needs {} MiB for {} uint16 labels, {} {} MiB{}", display, bytes >> 20,
                                              detail::dims_string(g.dims), opts.max_bytes ? "the memory limit is" : "the machine has",
                                              limit >> 20, opts.max_bytes ? "" : " available"));
  out = LabelVolume(g, 0);
  ZarrBox box;
  box.begin = {0, 0, 0};
  box.end = {g.dims[2], g.dims[1], g.dims[0]};
  img.arrays[0].read_region(box, DataType::UInt16, out.data.data());
  fill_info(img, 0, g, info);
  return true;
}

}  // namespace hewmesh::io
