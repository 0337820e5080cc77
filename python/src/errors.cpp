#include "errors.h"

#include <hewmesh/error.h>

#include <new>
#include <string>

namespace hewmesh::python {

namespace {

struct Classes {
  PyObject* error = nullptr;
  PyObject* input = nullptr;
  PyObject* device = nullptr;
  PyObject* internal = nullptr;
};

Classes& classes() {
  static Classes c;  // created once at import, never freed (as module-level exception types are)
  return c;
}

PyObject* make_class(py::module_& m, const char* name, const char* doc, PyObject* bases) {
  const std::string qualified = std::string("hewmesh.") + name;
  PyObject* cls = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases, nullptr);
  if (!cls) throw py::error_already_set();
  m.add_object(name, py::reinterpret_borrow<py::object>(cls));
  return cls;
}

PyObject* class_for(ErrorKind k) {
  const Classes& c = classes();
  switch (k) {
    case ErrorKind::InvalidInput:
    case ErrorKind::Io:
    case ErrorKind::Unsupported: return c.input;
    case ErrorKind::Device: return c.device;
    case ErrorKind::Internal:
    case ErrorKind::Cancelled: break;
  }
  return c.internal;
}

void raise(PyObject* cls, const char* message, const char* kind, int code) {
  py::object exc = py::reinterpret_borrow<py::object>(cls)(message);
  exc.attr("kind") = kind;
  exc.attr("exit_code") = code;
  PyErr_SetObject(cls, exc.ptr());
}

}  // namespace

void register_errors(py::module_& m) {
  Classes& c = classes();
  c.error = make_class(m, "Error", "A hewmesh error; .kind names its kind, .exit_code is the hewmesh command's exit code for it.",
                       PyExc_Exception);
  py::tuple input_bases = py::make_tuple(py::handle(c.error), py::handle(PyExc_ValueError));
  c.input = make_class(m, "InputError",
                       "Bad input or parameters, a file that cannot be read or written, an unsupported format or type (exit 2).",
                       input_bases.ptr());
  c.device = make_class(m, "DeviceError", "No usable compute device, or a device failure (exit 3).", c.error);
  c.internal = make_class(m, "InternalError", "A broken invariant: a bug in hewmesh (exit 70).", c.error);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      if (e.kind() == ErrorKind::Cancelled) {
        PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
        return;
      }
      raise(class_for(e.kind()), e.what(), to_string(e.kind()), exit_code(e.kind()));
    } catch (const py::error_already_set&) {
      throw;
    } catch (const py::builtin_exception&) {
      throw;
    } catch (const std::bad_alloc&) {
      throw;
    } catch (const std::exception& e) {
      raise(classes().internal, (std::string("internal error: ") + e.what()).c_str(), to_string(ErrorKind::Internal),
            exit_code(ErrorKind::Internal));
    }
  });
}

}  // namespace hewmesh::python
