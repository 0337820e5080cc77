"""Arrays in any memory order and voxel type, nibabel images with oblique affines, and the zero-copy
outputs."""
import nibabel as nib
import numpy as np
import pytest

import hewmesh
from conftest import canonical, label_blocks, spheres


def oblique_affine():
    """A rotation about an oblique axis, anisotropic voxels and an offset: no axis-aligned shortcut holds."""
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    a = np.radians(35.0)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    rot = np.eye(3) + np.sin(a) * k + (1 - np.cos(a)) * k @ k
    aff = np.eye(4)
    aff[:3, :3] = rot @ np.diag([0.9, 1.3, 2.1])
    aff[:3, 3] = [-40.0, 12.5, 7.25]
    return aff


def test_c_fortran_and_strided_arrays_segment_alike():
    img = spheres(24)
    ref, _ = hewmesh.segment(np.asfortranarray(img), spacing=(1.2, 1.2, 1.2))
    c, _ = hewmesh.segment(np.ascontiguousarray(img), spacing=(1.2, 1.2, 1.2))
    big = np.zeros((48, 24, 72), dtype=np.float32)
    big[::2, :, 1::3] = img
    strided = big[::2, :, 1::3]
    assert not strided.flags.c_contiguous and not strided.flags.f_contiguous
    s, _ = hewmesh.segment(strided, spacing=(1.2, 1.2, 1.2))
    np.testing.assert_array_equal(c.data, ref.data)
    np.testing.assert_array_equal(s.data, ref.data)
    rev = np.ascontiguousarray(img[::-1])[::-1]  # negative strides
    r, _ = hewmesh.segment(rev, spacing=(1.2, 1.2, 1.2))
    np.testing.assert_array_equal(r.data, ref.data)


@pytest.mark.parametrize("dtype", ["uint8", "int8", "uint16", "int16", "uint32", "int32", "float32", "float64",
                                   ">i2", ">f4", "int64"])
def test_every_voxel_type_reads_as_its_values(dtype):
    rng = np.random.default_rng(3)
    lo = -100 if np.dtype(dtype).kind in "if" else 0
    values = rng.integers(lo, 100, size=(7, 5, 3)).astype(dtype)
    v = hewmesh.Volume(values, spacing=(1, 1, 1))
    # save_volume/load_volume go through the engine's conversion: the values come back exactly.
    import tempfile, os
    with tempfile.TemporaryDirectory() as d:
        hewmesh.save_volume(v, os.path.join(d, "v.nii"))
        back = hewmesh.load_volume(os.path.join(d, "v.nii"))
    np.testing.assert_array_equal(back.data, values.astype(np.float64))


def test_outputs_are_fortran_ordered_views_of_the_engines_memory():
    labels, _ = hewmesh.segment(spheres(20), spacing=(1, 1, 1))
    assert labels.data.dtype == np.uint16 and labels.data.flags.f_contiguous
    assert not labels.data.flags.owndata and labels.data.base is not None
    mesh, _ = hewmesh.mesh_tet(labels)
    for a in (mesh.points, mesh.cells, mesh.materials):
        assert not a.flags.owndata and a.flags.c_contiguous
    assert mesh.points.dtype == np.float64 and mesh.cells.dtype == np.int32 and mesh.materials.dtype == np.uint16


def test_an_oblique_nibabel_image_keeps_its_geometry(tmp_path):
    lab = label_blocks()
    aff = oblique_affine()
    img = nib.Nifti1Image(lab, aff)
    oblique, report = hewmesh.mesh_tet(img)
    straight, _ = hewmesh.mesh_tet(lab, spacing=(1, 1, 1))
    # The same cells; each point is the affine applied to the voxel-index point of the plain mesh.
    mapped = straight.points @ aff[:3, :3].T + aff[:3, 3]
    np.testing.assert_allclose(oblique.points, mapped, atol=1e-9)
    np.testing.assert_array_equal(oblique.cells, straight.cells)
    # Volumes: voxel counts times the voxel volume |det A|, material by material.
    det = abs(np.linalg.det(aff[:3, :3]))
    for m in (1, 2):
        assert report["materials"][str(m)]["volume"] == pytest.approx(np.count_nonzero(lab == m) * det, rel=1e-9)
    # Labels written and read back keep the affine; nibabel sees it too.
    labels, _ = hewmesh.segment(nib.Nifti1Image(spheres(16), aff), classes=3)
    np.testing.assert_allclose(labels.affine, aff, atol=1e-12)
    hewmesh.save_labels(labels, tmp_path / "l.nii.gz")
    back = nib.load(tmp_path / "l.nii.gz")
    np.testing.assert_allclose(back.affine, aff, atol=1e-5)
    np.testing.assert_array_equal(np.asanyarray(back.dataobj), labels.data)


def test_array_axes_are_nibabels_i_j_k():
    lab = label_blocks()
    mesh, _ = hewmesh.mesh_tet(lab, spacing=(1, 2, 3))
    # Material 2 occupies i 5..11, j 4..7, k 3..5: its points lie within those voxels' extent.
    pts = mesh.points[np.unique(mesh.cells[mesh.materials == 2])]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    np.testing.assert_allclose(lo, [4.5, 2 * 3.5, 3 * 2.5], atol=1e-9)
    np.testing.assert_allclose(hi, [11.5, 2 * 7.5, 3 * 5.5], atol=1e-9)


def test_load_volume_agrees_with_nibabel(image_file):
    v = hewmesh.load_volume(image_file)
    img = nib.load(image_file)
    np.testing.assert_array_equal(v.data, img.get_fdata(dtype=np.float32))
    np.testing.assert_allclose(v.affine, img.affine, atol=1e-6)
    assert v.spacing == pytest.approx((1.2, 1.2, 1.2))
    nib_again = v.to_nibabel()
    np.testing.assert_allclose(nib_again.affine, img.affine, atol=1e-6)


def test_scaled_nifti_is_read_as_hewmeshs_reader_scales_it(tmp_path):
    data = (np.arange(6 * 5 * 4).reshape(6, 5, 4) % 97).astype(np.int16)
    img = nib.Nifti1Image(data, np.eye(4))
    img.header.set_slope_inter(0.37, -4.1)
    f = tmp_path / "scaled.nii"
    nib.save(img, f)
    ours = hewmesh.load_volume(f)
    from hewmesh import _volume
    t = _volume.volume_tuple(nib.load(f))
    assert t[4] == pytest.approx(0.37) and t[5] == pytest.approx(-4.1)
    np.testing.assert_allclose(ours.data, np.asanyarray(nib.load(f).dataobj), rtol=1e-6)
