// The parts of the _hewmesh extension, each adding its functions to the module (module.cpp).
#pragma once
#include <pybind11/pybind11.h>

namespace hewmesh::python {

void bind_io(pybind11::module_& m);      // load_volume, load_labels, save_volume, save_labels, read_mesh, write_mesh
void bind_stages(pybind11::module_& m);  // segment, mesh_tet, mesh_hex
void bind_meshes(pybind11::module_& m);  // smooth, improve, check, quality
void bind_run(pybind11::module_& m);     // run, defaults

}  // namespace hewmesh::python
