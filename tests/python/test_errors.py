"""Bad arguments raise hewmesh.Error subclasses with the message the hewmesh command prints."""
import numpy as np
import pytest

import hewmesh
from conftest import label_blocks, run_cli, spheres


def cli_message(hewmesh_bin, *args):
    p = run_cli(hewmesh_bin, *args, check=False)
    assert p.returncode == 2, p.stderr
    line = p.stderr.strip().splitlines()[0]
    return line.removeprefix("hewmesh: error: ")


@pytest.mark.parametrize("cli_args,call", [
    (["segment", "{img}", "-o", "{out}", "--classes", "1"], lambda img: hewmesh.segment(img, classes=1)),
    (["segment", "{img}", "-o", "{out}", "--omega", "11"], lambda img: hewmesh.segment(img, omega=11)),
    (["segment", "{img}", "-o", "{out}", "--method", "fcm"], lambda img: hewmesh.segment(img, method="fcm")),
    (["segment", "{img}", "-o", "{out}", "--lambda", "-1"], lambda img: hewmesh.segment(img, lambda_=-1.0)),
    (["segment", "{img}", "-o", "{out}", "--init", "kpp"], lambda img: hewmesh.segment(img, init="kpp")),
    (["--device", "tpu", "segment", "{img}", "-o", "{out}"], lambda img: hewmesh.segment(img, device="tpu")),
    (["run", "{img}", "-o", "{dir}", "--mesh", "quad"], lambda img: hewmesh.run(img, "{dir}", mesh="quad")),
    (["run", "{img}", "-o", "{dir}", "--from", "middle"], lambda img: hewmesh.run(img, "{dir}", from_="middle")),
    (["run", "{img}", "-o", "{dir}", "--flow", "heat"], lambda img: hewmesh.run(img, "{dir}", flow="heat")),
])
def test_image_options_fail_as_the_cli_does(hewmesh_bin, image_file, tmp_path, cli_args, call):
    subst = {"{img}": str(image_file), "{out}": str(tmp_path / "l.nii.gz"), "{dir}": str(tmp_path / "d")}
    expected = cli_message(hewmesh_bin, *[subst.get(a, a) for a in cli_args])
    with pytest.raises(hewmesh.InputError) as e:
        call(str(image_file))
    assert str(e.value) == expected
    assert e.value.exit_code == 2 and isinstance(e.value, hewmesh.Error) and isinstance(e.value, ValueError)


@pytest.mark.parametrize("cli_args,call", [
    (["mesh", "{lab}", "-o", "{mesh}", "--step", "20"], lambda lab: hewmesh.mesh_tet(lab, step=20)),
    (["mesh", "{lab}", "-o", "{mesh}", "--step", "11"], lambda lab: hewmesh.mesh_tet(lab, step=11)),
    (["mesh", "{lab}", "-o", "{mesh}", "--flow", "heat"], lambda lab: hewmesh.mesh_tet(lab, flow="heat")),
    (["mesh", "{lab}", "-o", "{mesh}", "--adaptive", "--mass-centre", "0.5"],
     lambda lab: hewmesh.mesh_tet(lab, adaptive=True, mass_centre=0.5)),
    (["mesh", "{lab}", "-o", "{mesh}", "--type", "hex", "--adaptive", "--max-level", "6"],
     lambda lab: hewmesh.mesh_hex(lab, adaptive=True, max_level=6)),
])
def test_mesh_options_fail_as_the_cli_does(hewmesh_bin, tmp_path, cli_args, call):
    lab = tmp_path / "lab.nii.gz"
    hewmesh.save_labels(label_blocks(), lab, spacing=(1, 1, 1))
    subst = {"{lab}": str(lab), "{mesh}": str(tmp_path / "m.vtu")}
    expected = cli_message(hewmesh_bin, *[subst.get(a, a) for a in cli_args])
    with pytest.raises(hewmesh.InputError) as e:
        call(hewmesh.load_labels(lab))
    # The CLI names the file where the Python call names its argument ("labels").
    assert str(e.value) == expected.replace(str(lab), "labels")


def test_improve_options_fail_as_the_cli_does(hewmesh_bin, tmp_path):
    mesh, _ = hewmesh.mesh_tet(label_blocks())
    mesh.write(tmp_path / "m.vtu")
    for args, kwargs in [(["--max-passes", "0"], {"max_passes": 0}),
                         (["--cleanup-targets", "0.3,30,20"], {"cleanup_targets": (0.3, 30, 20)})]:
        expected = cli_message(hewmesh_bin, "improve", tmp_path / "m.vtu", "-o", tmp_path / "o.vtu", *args)
        with pytest.raises(hewmesh.InputError) as e:
            hewmesh.improve(mesh, **kwargs)
        assert str(e.value) == expected


def test_labels_that_are_not_integers_are_refused_naming_the_first():
    lab = label_blocks().astype(np.float32)
    lab[3, 4, 5] = 1.5
    lab[0, 0, 0] = -2
    with pytest.raises(hewmesh.InputError, match=r"labels: not a label image: 1 non-integer, 1 negative voxel values "
                                                 r"\(first at voxel 0,0,0: -2\); expected integers 0\.\.65535"):
        hewmesh.mesh_tet(lab)


def test_meshes_with_bad_indices_or_shapes_are_refused():
    pts = np.zeros((4, 3))
    with pytest.raises(hewmesh.InputError, match="cell 0 has vertex index 7, outside 0..3"):
        hewmesh.quality(hewmesh.Mesh(pts, [[0, 1, 2, 7]]))
    with pytest.raises(hewmesh.InputError, match=r"cells must be a \(#cells, 4\)"):
        hewmesh.Mesh(pts, [[0, 1, 2]])
    with pytest.raises(hewmesh.InputError, match="not a valid tet mesh"):
        hewmesh.improve(hewmesh.Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 2, 1, 3]]))


def test_broken_meshes_are_reported_and_refused_under_strict():
    flipped = hewmesh.Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 2, 1, 3]])
    r = hewmesh.check(flipped)
    assert not r["ok"] and r["non_positive_tets"] == 1
    with pytest.raises(hewmesh.InputError, match="mesh: the mesh breaks its invariants"):
        hewmesh.check(flipped, strict=True)


def test_unsupported_voxel_types_and_shapes_are_refused():
    with pytest.raises(hewmesh.InputError, match="voxel type complex128 is not supported"):
        hewmesh.segment(np.zeros((4, 4, 4), dtype=complex))
    with pytest.raises(hewmesh.InputError, match="expected a 3-D array"):
        hewmesh.segment(np.zeros((4, 4)))
    with pytest.raises(hewmesh.InputError, match="the image is constant"):
        hewmesh.segment(np.ones((4, 4, 4)))


def test_missing_files_raise_input_error_naming_them(tmp_path):
    with pytest.raises(hewmesh.InputError, match="nope.nii"):
        hewmesh.load_volume(tmp_path / "nope.nii")
    with pytest.raises(hewmesh.InputError, match="unknown|extension|format"):
        hewmesh.Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 1, 2, 3]]).write(tmp_path / "m.xyz")
