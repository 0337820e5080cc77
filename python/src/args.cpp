#include "args.h"

#include <hewmesh/error.h>
#include <hewmesh/pipeline/device_policy.h>

#include <fmt/format.h>

#include <type_traits>

#include "arrays.h"

namespace hewmesh::python {

Volume volume_arg(const py::tuple& t, const std::string& name) {
  if (t.size() != 6) fail(ErrorKind::Internal, "internal error: a volume argument is (data, affine, sform, qform, slope, inter)");
  const py::array data = t[0].cast<py::array>();
  const Grid g = grid_from(data, t[1], t[2].cast<int>(), t[3].cast<int>(), name);
  return volume_from_array(data, g, t[4].cast<double>(), t[5].cast<double>(), name);
}

LabelVolume labels_arg(const py::tuple& t, const std::string& name) {
  if (t.size() < 4) fail(ErrorKind::Internal, "internal error: a labels argument is (data, affine, sform, qform)");
  const py::array data = t[0].cast<py::array>();
  return labels_from_array(data, grid_from(data, t[1], t[2].cast<int>(), t[3].cast<int>(), name), name);
}

py::tuple volume_result(Volume&& v) {
  const Grid g = v.grid;
  return py::make_tuple(volume_array(std::move(v)), affine_array(g), g.sform_code, g.qform_code);
}

py::tuple labels_result(LabelVolume&& v) {
  const Grid g = v.grid;
  return py::make_tuple(labels_array(std::move(v)), affine_array(g), g.sform_code, g.qform_code);
}

MeshArg mesh_arg(const py::tuple& t, const std::string& name) {
  if (t.size() != 3) fail(ErrorKind::Internal, "internal error: a mesh argument is (points, cells, materials)");
  const py::array points = t[0].cast<py::array>(), cells = t[1].cast<py::array>();
  MeshArg m;
  if (cells.ndim() == 2 && cells.shape(1) == 8) {
    m.hexahedral = true;
    m.hexes = hex_mesh_from(points, cells, t[2], name);
  } else if (cells.ndim() == 2 && cells.shape(1) == 4) {
    m.tets = tet_mesh_from(points, cells, t[2], name);
  } else {
    fail(ErrorKind::InvalidInput, name + ": cells must be a (#cells, 4) array of tets or a (#cells, 8) array of hexes");
  }
  return m;
}

gpu::DeviceChoice device_arg(const std::string& device) {
  if (device != "auto" && device != "gpu" && device != "cpu")
    fail(ErrorKind::InvalidInput, "--device: " + device + " not in {auto,gpu,cpu}");
  return gpu::parse_device_choice(device);
}

flow::SmoothInterfacesParams flow_arg(const std::string& flow, std::optional<int> steps, double dt) {
  if (flow != "gho" && flow != "gho-iso" && flow != "laplace" && flow != "none")
    fail(ErrorKind::InvalidInput, "--flow: " + flow + " not in {gho,gho-iso,laplace,none}");
  if (steps && *steps < 0) fail(ErrorKind::InvalidInput, fmt::format("--steps: Value {} is negative; expected a count >= 0", *steps));
  if (!(dt > 0)) fail(ErrorKind::InvalidInput, fmt::format("--dt: Value {} is not a positive number", dt));
  flow::SmoothInterfacesParams p;
  p.flow.flow = flow::parse_flow_kind(flow);
  p.flow.steps = steps ? *steps : (p.flow.flow == flow::FlowKind::GhoIso ? 150 : 100);
  p.flow.dt = dt;
  return p;
}

std::unique_ptr<gpu::Context> open_device(gpu::DeviceChoice choice, LongCall& call) {
  std::string line;
  auto ctx = pipeline::open_device(choice, &line);
  if (!line.empty()) call.notice(line);
  return ctx;
}

DeviceFlow open_surface_flow(gpu::DeviceChoice choice, LongCall& call) {
  DeviceFlow d;
  d.ctx = open_device(choice, call);
  d.flow = pipeline::surface_flow(choice, d.ctx.get());
  return d;
}

template <class T>
void check_range(const char* option, T value, T lo, T hi) {
  if (value >= lo && value <= hi) return;
  if constexpr (std::is_floating_point_v<T>)  // CLI11 prints a floating range with six decimals
    fail(ErrorKind::InvalidInput, fmt::format("{}: Value {} not in range {:.6f} to {:.6f}", option, value, lo, hi));
  else
    fail(ErrorKind::InvalidInput, fmt::format("{}: Value {} not in range {} to {}", option, value, lo, hi));
}

template void check_range<int>(const char*, int, int, int);
template void check_range<double>(const char*, double, double, double);

}  // namespace hewmesh::python
