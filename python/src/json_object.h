// nlohmann::json -> Python objects: objects become dicts, arrays lists, numbers int or float,
// strings str, booleans bool, null None.
#pragma once
#include <nlohmann/json.hpp>
#include <pybind11/pybind11.h>

namespace hewmesh::python {

pybind11::object to_python(const nlohmann::json& j);

}  // namespace hewmesh::python
