"""The package's surface: keyword defaults equal the engine's and the CLI's, stubs name what the
extension has, help() reads like the CLI's help."""
import ast
import inspect
from pathlib import Path

import hewmesh
from hewmesh import _hewmesh


def test_keyword_defaults_are_the_engines_and_the_clis():
    d = _hewmesh.defaults()
    for fn, key in [(hewmesh.segment, "segment"), (hewmesh.mesh_tet, "mesh_tet"), (hewmesh.mesh_hex, "mesh_hex"),
                    (hewmesh.smooth, "smooth"), (hewmesh.improve, "improve"), (hewmesh.run, "run")]:
        params = inspect.signature(fn).parameters
        for name, value in d[key].items():
            default = params[name].default
            if isinstance(value, tuple):
                default = tuple(default)
            assert default == value, f"{key}({name}=...): {default!r} here, {value!r} in the engine"


def test_the_stubs_name_every_function_of_the_extension():
    stub = Path(_hewmesh.__file__).with_name("_hewmesh.pyi")
    tree = ast.parse(stub.read_text())
    stubbed = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    public = {n for n in dir(_hewmesh) if not n.startswith("_")}
    assert public == stubbed


def test_help_reads_like_the_cli_help():
    for fn in (hewmesh.segment, hewmesh.mesh_tet, hewmesh.mesh_hex, hewmesh.smooth, hewmesh.improve, hewmesh.run):
        doc = inspect.getdoc(fn)
        assert "`hewmesh " in doc.splitlines()[0] or "as `hewmesh" in doc
        for name in inspect.signature(fn).parameters:
            assert name in doc, f"{fn.__name__}: {name} is not described"


def test_errors_form_one_hierarchy():
    assert issubclass(hewmesh.InputError, hewmesh.Error) and issubclass(hewmesh.InputError, ValueError)
    assert issubclass(hewmesh.DeviceError, hewmesh.Error) and issubclass(hewmesh.InternalError, hewmesh.Error)
    assert hewmesh.__version__
