"""Meshes round-trip through meshio: ours to meshio and its files, and meshio's back to ours."""
import meshio
import numpy as np
import pytest

import hewmesh
from conftest import canonical, label_blocks


@pytest.fixture(scope="module")
def tets():
    return hewmesh.mesh_tet(label_blocks(), spacing=(1, 1.5, 2))[0]


@pytest.fixture(scope="module")
def hexes():
    return hewmesh.mesh_hex(label_blocks(), spacing=(1, 1.5, 2))[0]


@pytest.mark.parametrize("which", ["tets", "hexes"])
def test_to_meshio_and_back_is_the_same_mesh(request, which):
    mesh = request.getfixturevalue(which)
    m = mesh.to_meshio()
    assert m.cells[0].type == ("tetra" if which == "tets" else "hexahedron")
    back = hewmesh.Mesh.from_meshio(m)
    np.testing.assert_array_equal(back.points, mesh.points)
    np.testing.assert_array_equal(back.cells, mesh.cells)
    np.testing.assert_array_equal(back.materials, mesh.materials)


@pytest.mark.parametrize("which,ext", [("tets", "vtu"), ("tets", "msh"), ("tets", "mesh"), ("hexes", "vtu"),
                                       ("hexes", "mesh")])
def test_meshio_reads_our_files_and_we_read_meshios(request, tmp_path, which, ext):
    mesh = request.getfixturevalue(which)
    ours = tmp_path / f"ours.{ext}"
    mesh.write(ours)
    read = hewmesh.Mesh.from_meshio(meshio.read(ours))
    # meshio gives a .msh file's cells by entity (one per material): compare them in a canonical order.
    (pa, ca), (pb, cb) = canonical(read), canonical(mesh)
    np.testing.assert_allclose(pa, pb, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(ca, cb)
    if ext == "msh":
        return  # the readers take .vtu and .mesh
    theirs = tmp_path / f"theirs.{ext}"
    m = mesh.to_meshio()
    if ext == "mesh":
        m.cell_data = {"medit:ref": m.cell_data["material"]}
    meshio.write(theirs, m, **({"compression": None} if ext == "vtu" else {}))
    back = hewmesh.read_mesh(theirs)
    np.testing.assert_allclose(back.points, mesh.points, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(back.cells, mesh.cells)
    np.testing.assert_array_equal(back.materials, mesh.materials)
    assert hewmesh.check(back)["ok"]


def test_a_meshio_mesh_is_accepted_where_a_mesh_is(tets):
    assert hewmesh.quality(tets.to_meshio()) == hewmesh.quality(tets)


def test_to_pyvista_says_what_it_needs_without_pyvista(tets):
    try:
        import pyvista  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="PyVista"):
            tets.to_pyvista()
    else:
        grid = tets.to_pyvista()
        assert grid.n_cells == tets.n_cells
