"""Small helpers shared by the package's modules."""
from __future__ import annotations

import os

from . import _hewmesh


def input_error(message: str) -> Exception:
    """hewmesh.InputError with the attributes the extension's errors carry (kind, exit_code)."""
    e = _hewmesh.InputError(message)
    e.kind = "invalid input"
    e.exit_code = 2
    return e


def device(value):
    """--device: the argument, else $HEWMESH_DEVICE, else auto (as the CLI)."""
    return value if value is not None else os.environ.get("HEWMESH_DEVICE", "auto")


def on_off(name: str, value) -> bool:
    """A CLI on|off option as a bool: True/False or "on"/"off"."""
    if isinstance(value, str):
        if value not in ("on", "off"):
            raise input_error(f"--{name}: {value} not in {{on,off}}")
        return value == "on"
    return bool(value)
