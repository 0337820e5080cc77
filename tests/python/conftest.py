"""Shared fixtures: the hewmesh package (the tests skip when it is not built), the hewmesh command for
comparisons ($HEWMESH_BIN, set by ctest), and small generated volumes."""
import os
import subprocess
import sys

import numpy as np
import pytest

hewmesh = pytest.importorskip("hewmesh", reason="the hewmesh Python module is not built (PYTHONPATH=build/python)")


@pytest.fixture(scope="session")
def hewmesh_bin():
    b = os.environ.get("HEWMESH_BIN")
    if not b or not os.path.exists(b):
        pytest.skip("HEWMESH_BIN (the hewmesh command, for comparisons) is not set")
    return b


def run_cli(hewmesh_bin, *args, check=True):
    """Runs the hewmesh command quietly on the CPU; returns the CompletedProcess."""
    env = dict(os.environ, HEWMESH_DEVICE=os.environ.get("HEWMESH_DEVICE", "auto"))
    p = subprocess.run([hewmesh_bin, "-q", *map(str, args)], capture_output=True, text=True, env=env)
    if check and p.returncode != 0:
        raise AssertionError(f"hewmesh {' '.join(map(str, args))} failed ({p.returncode}): {p.stderr}")
    return p


def spheres(n=32, spacing=1.2, seed=1):
    """An image of nested spheres (bright core, mid shell, dark shell) on a zero background, with noise,
    indexed [i, j, k] (as nibabel's arrays): float32, C-ordered."""
    rng = np.random.default_rng(seed)
    c = (n - 1) / 2.0
    i, j, k = np.meshgrid(np.arange(n), np.arange(n), np.arange(n), indexing="ij")
    # off-centre along i so that the axes cannot be swapped unnoticed
    r = np.sqrt(((i - c) * 1.15) ** 2 + (j - c) ** 2 + (k - c - 1) ** 2)
    mean = np.select([r < 0.19 * n, r < 0.34 * n, r < 0.5 * n], [150.0, 100.0, 50.0], 0.0)
    img = mean + np.where(mean > 0, rng.normal(0, 4.0, mean.shape), 0.0)
    return img.astype(np.float32)


def label_blocks(n=(14, 12, 10)):
    """Integer labels: two materials in an asymmetric arrangement (no symmetry hides a swapped axis)."""
    lab = np.zeros(n, dtype=np.uint8)
    lab[2:10, 2:9, 2:8] = 1
    lab[5:12, 4:8, 3:6] = 2
    return lab


@pytest.fixture()
def image_file(tmp_path):
    import nibabel as nib

    img = spheres()
    f = tmp_path / "spheres.nii.gz"
    aff = np.diag([1.2, 1.2, 1.2, 1.0])
    aff[:3, 3] = -19
    nib.save(nib.Nifti1Image(img, aff), f)
    return f


def canonical(mesh):
    """The mesh with its points sorted lexicographically and its cells (renumbered, with their
    material) sorted as rows: two meshes with the same cells compare equal however they are numbered."""
    pts, cells, mats = np.asarray(mesh.points), np.asarray(mesh.cells), np.asarray(mesh.materials)
    order = np.lexsort(pts.T[::-1])
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    cells = rank[cells]
    rows = np.column_stack([mats.astype(np.int64), cells])
    rows = rows[np.lexsort(rows.T[::-1])]
    return pts[order], rows


def python_exe():
    return sys.executable
