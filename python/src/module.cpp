// _hewmesh: the compiled part of the hewmesh Python package (python/hewmesh), one function per CLI
// command on numpy arrays. The package wraps these in keyword-argument functions with the CLI's
// defaults and docstrings; call those, not these.
#include <pybind11/pybind11.h>

#include "bindings.h"
#include "errors.h"

PYBIND11_MODULE(_hewmesh, m) {
  m.doc() = "hewmesh's engine on numpy arrays (the compiled part of the hewmesh package)";
  m.attr("__version__") = HEWMESH_VERSION;
  hewmesh::python::register_errors(m);
  hewmesh::python::bind_io(m);
  hewmesh::python::bind_stages(m);
  hewmesh::python::bind_meshes(m);
  hewmesh::python::bind_run(m);
}
