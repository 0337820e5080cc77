// The arguments the Python layer (python/hewmesh) hands to the extension: volumes as tuples
// (data, affine, sform_code, qform_code[, slope, inter]), meshes as tuples (points, cells, materials),
// and the options every computing call shares (device, flow). What comes back: volumes as
// (data, affine, sform_code, qform_code) tuples, meshes as (points, cells, materials) tuples (arrays.h).
#pragma once
#include <hewmesh/flow/smooth_hex_interfaces.h>
#include <hewmesh/flow/smooth_interfaces.h>
#include <hewmesh/gpu/context.h>
#include <hewmesh/hex_mesh.h>
#include <hewmesh/tet_mesh.h>
#include <hewmesh/volume.h>

#include <pybind11/pybind11.h>

#include <memory>
#include <optional>
#include <string>

#include "long_call.h"

namespace hewmesh::python {

namespace py = pybind11;

Volume volume_arg(const py::tuple& t, const std::string& name);
LabelVolume labels_arg(const py::tuple& t, const std::string& name);
py::tuple volume_result(Volume&& v);
py::tuple labels_result(LabelVolume&& v);

// A mesh tuple holds tets when its cells have 4 columns, hexes when 8.
struct MeshArg {
  bool hexahedral = false;
  TetMesh tets;
  HexMesh hexes;
  std::size_t elements() const { return hexahedral ? hexes.hexes.size() : tets.tets.size(); }
};
MeshArg mesh_arg(const py::tuple& t, const std::string& name);

// --device as the CLI parses it ("--device: foo not in {auto,gpu,cpu}").
gpu::DeviceChoice device_arg(const std::string& device);

// --flow / --steps / --dt as hewmesh smooth and hewmesh mesh take them: steps unset is the paper's count
// (100, or 150 for gho-iso).
flow::SmoothInterfacesParams flow_arg(const std::string& flow, std::optional<int> steps, double dt);

// The interface smoothing's surface flow under a device choice with the context it runs on, opened on
// the calling thread with the GIL released; its fallback notice goes to call.notice.
struct DeviceFlow {
  std::unique_ptr<gpu::Context> ctx;
  flow::SurfaceFlowFn flow;
};
DeviceFlow open_surface_flow(gpu::DeviceChoice choice, LongCall& call);
std::unique_ptr<gpu::Context> open_device(gpu::DeviceChoice choice, LongCall& call);

// CLI11's range check message: "--name: Value v not in range lo to hi".
template <class T>
void check_range(const char* option, T value, T lo, T hi);

}  // namespace hewmesh::python
