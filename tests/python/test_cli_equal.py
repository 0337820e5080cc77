"""The Python functions give what the hewmesh command gives on the same input: labels voxel for voxel,
meshes cell for cell after a canonical sort, the same report keys and counts, the same run files."""
import json

import nibabel as nib
import numpy as np
import pytest

import hewmesh
from conftest import canonical, run_cli

pytestmark = pytest.mark.usefixtures("hewmesh_bin")


def same_mesh(a, b):
    pa, ca = canonical(a)
    pb, cb = canonical(b)
    assert a.kind == b.kind
    np.testing.assert_array_equal(pa, pb)
    np.testing.assert_array_equal(ca, cb)


def without_times(d):
    """A report without its timings (which differ between any two runs)."""
    if isinstance(d, dict):
        return {k: without_times(v) for k, v in d.items() if "seconds" not in k and k != "kernel_breakdown"}
    if isinstance(d, list):
        return [without_times(v) for v in d]
    return d


@pytest.fixture()
def cli_labels(hewmesh_bin, image_file, tmp_path):
    out = tmp_path / "labels_cli.nii.gz"
    run_cli(hewmesh_bin, "segment", image_file, "-o", out, "--report", tmp_path / "seg.json")
    return out, json.loads((tmp_path / "seg.json").read_text())


def test_segment_of_a_nibabel_image_equals_the_cli_voxel_for_voxel(image_file, cli_labels):
    out, cli_report = cli_labels
    labels, report = hewmesh.segment(nib.load(image_file))
    cli = np.asanyarray(nib.load(out).dataobj)
    assert labels.data.shape == cli.shape
    np.testing.assert_array_equal(labels.data, cli)
    np.testing.assert_allclose(labels.affine, nib.load(out).affine, atol=1e-6)
    assert without_times(report).keys() == without_times(cli_report).keys()
    assert report["iterations"] == cli_report["iterations"]
    assert report["energy_history"] == cli_report["energy_history"]
    assert report["class_voxels"] == cli_report["class_voxels"]


def test_segment_options_reach_the_engine_as_the_cli_passes_them(hewmesh_bin, image_file, tmp_path):
    out = tmp_path / "k.nii.gz"
    run_cli(hewmesh_bin, "segment", image_file, "-o", out, "--method", "kmeans", "--classes", "3", "--bias", "off",
            "--seed", "7", "--max-iter", "9")
    labels, report = hewmesh.segment(str(image_file), method="kmeans", classes=3, bias="off", seed=7, max_iter=9)
    np.testing.assert_array_equal(labels.data, np.asanyarray(nib.load(out).dataobj))
    assert report["method"] == "kmeans" and report["classes"] == 3 and report["init"] == "random"


@pytest.mark.parametrize("args,kwargs", [
    ([], {}),
    (["--step", "2"], {"step": 2}),
    (["--adaptive", "--max-level", "2"], {"adaptive": True, "max_level": 2}),
    (["--adaptive", "--size", "1=1,default=4"], {"adaptive": True, "size": "1=1,default=4"}),
    (["--flow", "gho", "--steps", "20", "--improve", "on"], {"flow": "gho", "steps": 20, "improve": True}),
])
def test_mesh_tet_equals_hewmesh_mesh(hewmesh_bin, cli_labels, tmp_path, args, kwargs):
    labels_file, _ = cli_labels
    out = tmp_path / "tet.vtu"
    run_cli(hewmesh_bin, "mesh", labels_file, "-o", out, "--report", tmp_path / "r.json", *args)
    mesh, report = hewmesh.mesh_tet(hewmesh.load_labels(labels_file), **kwargs)
    same_mesh(mesh, hewmesh.read_mesh(out))
    cli = json.loads((tmp_path / "r.json").read_text())
    for key in ("elements", "vertices", "dihedral_min", "dihedral_max", "joe_liu_min", "materials", "check",
                "bridged_faces", "cored_cells"):
        assert without_times(report[key]) == without_times(cli[key]), key
    assert report["check"]["ok"]


@pytest.mark.parametrize("args,kwargs", [
    ([], {}),
    (["--flow", "gho", "--steps", "10"], {"flow": "gho", "steps": 10}),
    (["--adaptive"], {"adaptive": True}),
])
def test_mesh_hex_equals_hewmesh_mesh_type_hex(hewmesh_bin, cli_labels, tmp_path, args, kwargs):
    labels_file, _ = cli_labels
    out = tmp_path / "hex.vtu"
    run_cli(hewmesh_bin, "mesh", labels_file, "-o", out, "--type", "hex", "--report", tmp_path / "r.json", *args)
    mesh, report = hewmesh.mesh_hex(hewmesh.load_labels(labels_file), **kwargs)
    same_mesh(mesh, hewmesh.read_mesh(out))
    cli = json.loads((tmp_path / "r.json").read_text())
    for key in ("elements", "vertices", "scaled_jacobian_min", "materials", "check", "pillowed_faces"):
        assert without_times(report[key]) == without_times(cli[key]), key


def test_smooth_improve_quality_and_check_equal_the_commands(hewmesh_bin, cli_labels, tmp_path):
    labels_file, _ = cli_labels
    raw = tmp_path / "raw.vtu"
    run_cli(hewmesh_bin, "mesh", labels_file, "-o", raw)
    run_cli(hewmesh_bin, "smooth", raw, "-o", tmp_path / "s.vtu", "--steps", "30")
    smoothed, sreport = hewmesh.smooth(hewmesh.read_mesh(raw), steps=30)
    same_mesh(smoothed, hewmesh.read_mesh(tmp_path / "s.vtu"))
    assert sreport["type"] == "tet" and sreport["inverted"] == 0

    run_cli(hewmesh_bin, "improve", tmp_path / "s.vtu", "-o", tmp_path / "i.vtu", "--max-passes", "3")
    improved, ireport = hewmesh.improve(smoothed, max_passes=3)
    same_mesh(improved, hewmesh.read_mesh(tmp_path / "i.vtu"))
    assert ireport["after"]["inverted"] == 0

    q = json.loads(run_cli(hewmesh_bin, "quality", tmp_path / "i.vtu", "--json").stdout)
    assert hewmesh.quality(improved) == q
    c = json.loads(run_cli(hewmesh_bin, "check", tmp_path / "i.vtu", "--json").stdout)
    assert without_times(hewmesh.check(improved)) == without_times(c)


def test_run_on_a_file_and_on_a_nibabel_image_writes_the_cli_files(hewmesh_bin, image_file, tmp_path):
    cli_dir, py_dir, mem_dir = tmp_path / "cli", tmp_path / "py", tmp_path / "mem"
    opts = ["--mesh-step", "2", "--steps", "20"]
    run_cli(hewmesh_bin, "run", image_file, "-o", cli_dir, *opts)
    r = hewmesh.run(image_file, py_dir, mesh_step=2, steps=20)
    m = hewmesh.run(nib.load(image_file), mem_dir, mesh_step=2, steps=20)
    for f in ("labels.nii.gz", "tet_raw.vtu", "tet.vtu", "hex.vtu"):
        assert (py_dir / f).read_bytes() == (cli_dir / f).read_bytes(), f
        assert (mem_dir / f).read_bytes() == (cli_dir / f).read_bytes(), f
    cli_report = json.loads((cli_dir / "report.json").read_text())
    assert without_times(r.report["stages"]) == without_times(cli_report["stages"])
    assert r.report["input"]["checksum"] == cli_report["input"]["checksum"]
    assert m.report["input"]["format"] == "memory"
    assert r.tet.n_cells == cli_report["stages"]["final_tet"]["elements"]
    np.testing.assert_array_equal(m.labels.data, r.labels.data)
