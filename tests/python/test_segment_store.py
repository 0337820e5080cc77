"""hewmesh.segment_store: an OME-Zarr image segmented into an OME-Zarr label store, in memory or block by
block past memory_limit, with the labels the CLI writes and the report it writes."""
import json

import numpy as np
import pytest

import hewmesh
from conftest import run_cli

zarr = pytest.importorskip("zarr", reason="python3-zarr is not installed")


@pytest.fixture(scope="module")
def phantom(tmp_path_factory, hewmesh_bin):
    d = tmp_path_factory.mktemp("store")
    run_cli(hewmesh_bin, "--device", "cpu", "bench", "segment", "--dims", "70,60,50", "--chunk", "16", "--store", d, "--keep")
    return d / "phantom.zarr"


def labels_of(store):
    return zarr.open(str(store), mode="r")["labels/segmentation/0"][:]


def test_streamed_store_equals_the_cli_and_agrees_with_the_in_memory_run(phantom, tmp_path, hewmesh_bin):
    seen = []
    r = hewmesh.segment_store(phantom, tmp_path / "s.zarr", stream=True, memory_limit="60M",
                              progress=lambda stage, f, detail: seen.append(f))
    assert r["streamed"]["dims"] == [70, 60, 50] and r["streamed"]["blocks"] >= 2
    assert sum(r["class_voxels"]) == 70 * 60 * 50
    assert seen and seen == sorted(seen) and 0 <= seen[0] and seen[-1] <= 1
    run_cli(hewmesh_bin, "--device", "cpu", "segment", phantom, "-o", tmp_path / "c.zarr", "--stream", "--memory-limit", "60M",
            "--report", tmp_path / "c.json")
    streamed = labels_of(tmp_path / "s.zarr")
    assert np.array_equal(streamed, labels_of(tmp_path / "c.zarr"))
    assert json.load(open(tmp_path / "c.json"))["streamed"]["frozen"] == r["streamed"]["frozen"]

    m = hewmesh.segment_store(phantom, tmp_path / "m.zarr")  # fits in memory: not streamed
    assert "streamed" not in m and m["iterations"] >= 1
    assert float((labels_of(tmp_path / "m.zarr") == streamed).mean()) > 0.97


def test_bad_stores_and_sizes_are_input_errors(phantom, tmp_path):
    with pytest.raises(hewmesh.InputError):
        hewmesh.segment_store(tmp_path / "missing.nii.gz", tmp_path / "x.zarr")
    with pytest.raises(hewmesh.InputError):
        hewmesh.segment_store(phantom, tmp_path / "x.nii.gz")
    with pytest.raises(hewmesh.InputError):
        hewmesh.segment_store(phantom, tmp_path / "x.zarr", memory_limit="lots")
    with pytest.raises(hewmesh.InputError):
        hewmesh.segment_store(phantom, tmp_path / "x.zarr", stream=True, memory_limit="1M")
    assert not (tmp_path / "x.zarr").exists()
