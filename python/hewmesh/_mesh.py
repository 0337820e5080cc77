"""Meshes: points, cells and materials as numpy arrays, with meshio, PyVista and hewmesh's mesh files."""
from __future__ import annotations

import os
from typing import Any, Optional

import numpy as np

from . import _hewmesh
from ._util import input_error

_MESHIO_TYPES = {4: "tetra", 8: "hexahedron"}


class Mesh:
    """A multi-material tetrahedral or hexahedral mesh in world coordinates (mm).

    points     (#points, 3) float64
    cells      (#cells, 4) int32 tets, positively oriented, or (#cells, 8) int32 hexes in VTK order
    materials  (#cells,) uint16, the label each cell was made from (0 is background)

    Meshes that hewmesh returns hold views of its own arrays (no copy); a mesh handed to hewmesh is copied
    once into the engine's arrays and checked (shapes, finite points, indices in range).
    """

    __slots__ = ("points", "cells", "materials")

    def __init__(self, points: Any, cells: Any, materials: Any = None):
        self.points = np.asarray(points, dtype=np.float64)
        self.cells = np.asarray(cells)
        if self.cells.ndim != 2 or self.cells.shape[1] not in (4, 8):
            raise input_error("mesh: cells must be a (#cells, 4) array of tets or a (#cells, 8) array of hexes")
        self.materials = (np.ones(len(self.cells), dtype=np.uint16) if materials is None else np.asarray(materials))

    @property
    def kind(self) -> str:
        """"tet" or "hex"."""
        return "tet" if self.cells.shape[1] == 4 else "hex"

    @property
    def n_points(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_cells(self) -> int:
        return int(self.cells.shape[0])

    def material_list(self) -> list:
        """The distinct materials present, ascending."""
        return [int(m) for m in np.unique(self.materials)]

    def astuple(self) -> tuple:
        return (self.points, self.cells, self.materials)

    def to_meshio(self) -> Any:
        """A meshio.Mesh with one "tetra" or "hexahedron" block and cell data "material" (int32)."""
        import meshio

        return meshio.Mesh(self.points, [(_MESHIO_TYPES[self.cells.shape[1]], self.cells)],
                           cell_data={"material": [self.materials.astype(np.int32)]})

    @classmethod
    def from_meshio(cls, m: Any, material: Optional[str] = None) -> "Mesh":
        """The tets (or, without tets, the hexes) of a meshio.Mesh, all blocks of that type in order.
        Materials from the cell data `material` (else "material", "medit:ref", "gmsh:physical"), else 1."""
        for kind in ("tetra", "hexahedron"):
            blocks = [i for i, b in enumerate(m.cells) if b.type == kind]
            if blocks:
                break
        else:
            raise input_error("mesh: the meshio mesh has no tetra or hexahedron cells")
        cells = np.concatenate([m.cells[i].data for i in blocks])
        names = [material] if material else ["material", "medit:ref", "gmsh:physical"]
        materials = None
        for name in names:
            if name in m.cell_data:
                materials = np.concatenate([np.asarray(m.cell_data[name][i]).reshape(-1) for i in blocks])
                break
        else:
            if material:
                raise input_error(f"mesh: no cell data named {material!r}")
        return cls(m.points[:, :3], cells, materials)

    def to_pyvista(self) -> Any:
        """A pyvista.UnstructuredGrid with cell data "material" (needs PyVista, which Debian 12 does not
        package: pip install pyvista)."""
        try:
            import pyvista as pv
        except ImportError as e:
            raise ImportError("to_pyvista needs PyVista (not in Debian 12: pip install pyvista); "
                              "to_meshio() and meshio work without it") from e
        cell_type = pv.CellType.TETRA if self.kind == "tet" else pv.CellType.HEXAHEDRON
        grid = pv.UnstructuredGrid({cell_type: np.asarray(self.cells, dtype=np.int64)}, self.points)
        grid.cell_data["material"] = self.materials.astype(np.int32)
        return grid

    def write(self, path: "os.PathLike[str] | str") -> None:
        """hewmesh's writers by extension: .vtu, .msh (Gmsh 4.1), .mesh (Medit), .inp (Abaqus); atomically."""
        _hewmesh.write_mesh(self.astuple(), os.fspath(path))

    @classmethod
    def read(cls, path: "os.PathLike[str] | str") -> "Mesh":
        """A .vtu, .msh, .mesh or .inp file of tets or hexes, as hewmesh's commands read it."""
        return wrap(_hewmesh.read_mesh(os.fspath(path)))

    def __repr__(self) -> str:
        return f"Mesh({self.n_cells} {'tets' if self.kind == 'tet' else 'hexes'}, {self.n_points} points, materials {self.material_list()})"


def wrap(t: tuple) -> Mesh:
    m = Mesh.__new__(Mesh)
    m.points, m.cells, m.materials = t
    return m


def mesh_tuple(mesh: Any) -> tuple:
    """(points, cells, materials) of a Mesh, a meshio.Mesh or a path."""
    if isinstance(mesh, Mesh):
        return mesh.astuple()
    if isinstance(mesh, (str, os.PathLike)):
        return _hewmesh.read_mesh(os.fspath(mesh))
    if hasattr(mesh, "cells") and hasattr(mesh, "points") and hasattr(mesh, "cell_data"):
        return Mesh.from_meshio(mesh).astuple()
    raise input_error("mesh: expected a hewmesh.Mesh, a meshio.Mesh or a mesh file")


def read_mesh(path: "os.PathLike[str] | str") -> Mesh:
    """Mesh.read(path)."""
    return Mesh.read(path)


def write_mesh(mesh: Any, path: "os.PathLike[str] | str") -> None:
    """Mesh.write for a Mesh or a meshio.Mesh."""
    _hewmesh.write_mesh(mesh_tuple(mesh), os.fspath(path))
