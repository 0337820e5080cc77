// Volume and mesh files through the engine's readers and writers (engine/include/hewmesh/io): the
// formats and checks of every hewmesh command.
#include <hewmesh/error.h>
#include <hewmesh/io/mesh_io.h>
#include <hewmesh/io/volume_io.h>

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>

#include "args.h"
#include "arrays.h"
#include "bindings.h"

namespace hewmesh::python {

namespace {

namespace fs = std::filesystem;

// --dims, --type, --spacing, --volume of every command that reads a volume.
io::ReadOptions read_options(const std::optional<std::string>& dims, const std::optional<std::string>& type,
                             const std::optional<std::string>& spacing, std::optional<int> volume) {
  io::ReadOptions o;
  if (dims) o.raw.dims = io::parse_dims(*dims);
  if (type) io::parse_raw_type(*type, o.raw);
  if (spacing) o.raw.spacing = io::parse_spacing(*spacing);
  o.volume_index = volume;
  return o;
}

py::tuple load_volume(const fs::path& path, const std::optional<std::string>& dims, const std::optional<std::string>& type,
                      const std::optional<std::string>& spacing, std::optional<int> volume, bool allow_nonfinite) {
  io::ReadOptions o = read_options(dims, type, spacing, volume);
  o.allow_nonfinite = allow_nonfinite;
  io::VolumeFileInfo info;
  Volume v;
  {
    py::gil_scoped_release release;
    v = io::read_volume(path, o, &info);
  }
  const std::string source = to_string(v.source_type);
  py::dict d;
  d["format"] = info.format;
  d["type"] = to_string(info.type);
  d["orientation"] = info.orientation;
  d["volumes"] = info.volumes;
  d["volume_index"] = info.volume_index;
  d["scl_slope"] = info.scl_slope;
  d["scl_inter"] = info.scl_inter;
  return py::make_tuple(volume_result(std::move(v)), source, d);
}

py::tuple load_labels(const fs::path& path, const std::optional<std::string>& dims, const std::optional<std::string>& type,
                      const std::optional<std::string>& spacing, std::optional<int> volume) {
  const io::ReadOptions o = read_options(dims, type, spacing, volume);
  LabelVolume v;
  {
    py::gil_scoped_release release;
    v = io::read_labels(path, o);
  }
  return labels_result(std::move(v));
}

void save_labels(const py::tuple& labels, const fs::path& path) {
  const LabelVolume v = labels_arg(labels, "labels");
  py::gil_scoped_release release;
  io::write_labels(v, path);
}

void save_volume(const py::tuple& image, const fs::path& path, const std::optional<std::string>& source_type) {
  Volume v = volume_arg(image, "image");
  if (source_type) {
    io::RawOptions r;
    io::parse_raw_type(*source_type, r);
    v.source_type = *r.type;
  }
  py::gil_scoped_release release;
  io::write_volume(v, path);
}

py::tuple read_mesh(const fs::path& path) {
  io::VolumeMeshFile f;
  {
    py::gil_scoped_release release;
    f = io::read_volume_mesh(path);
  }
  return f.hexahedral ? hex_mesh_arrays(std::move(f.hexes)) : tet_mesh_arrays(std::move(f.tets));
}

void write_mesh(const py::tuple& mesh, const fs::path& path) {
  const io::MeshFormat format = io::mesh_format(path);  // a bad extension before the copy
  const MeshArg m = mesh_arg(mesh, "mesh");
  py::gil_scoped_release release;
  if (m.hexahedral) io::write_hex_mesh(m.hexes, path, format);
  else io::write_tet_mesh(m.tets, path, format);
}

}  // namespace

void bind_io(py::module_& m) {
  m.def("load_volume", &load_volume, py::arg("path"), py::arg("dims"), py::arg("type"), py::arg("spacing"), py::arg("volume"),
        py::arg("allow_nonfinite"), "io::read_volume: ((data, affine, sform, qform), source type, file info).");
  m.def("load_labels", &load_labels, py::arg("path"), py::arg("dims"), py::arg("type"), py::arg("spacing"), py::arg("volume"),
        "io::read_labels: (data, affine, sform, qform) of uint16 labels.");
  m.def("save_labels", &save_labels, py::arg("labels"), py::arg("path"), "io::write_labels.");
  m.def("save_volume", &save_volume, py::arg("image"), py::arg("path"), py::arg("source_type"), "io::write_volume.");
  m.def("read_mesh", &read_mesh, py::arg("path"), "io::read_volume_mesh: (points, cells, materials).");
  m.def("write_mesh", &write_mesh, py::arg("mesh"), py::arg("path"), "io::write_tet_mesh / write_hex_mesh by extension.");
}

}  // namespace hewmesh::python
