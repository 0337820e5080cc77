// hewmesh.Error and its subclasses, and the translation of the engine's exceptions into them.
//
//   hewmesh.Error                       every error below; .kind (the engine's ErrorKind as a string,
//                                       e.g. "invalid input") and .exit_code (the CLI's exit code)
//   hewmesh.InputError(Error, ValueError)   bad input, a file that cannot be read or written, an
//                                       unsupported format or type (CLI exit 2)
//   hewmesh.DeviceError(Error)          no usable compute device or a device failure (exit 3)
//   hewmesh.InternalError(Error)        a broken invariant: a bug in hewmesh (exit 70)
// Error(Cancelled) becomes KeyboardInterrupt (exit 130). The message is the engine's, the line the CLI
// prints after "hewmesh: error: ".
#pragma once
#include <pybind11/pybind11.h>

namespace hewmesh::python {

namespace py = pybind11;

void register_errors(py::module_& m);

}  // namespace hewmesh::python
