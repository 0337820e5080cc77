"""The example in docs/python.md runs as written, on a small generated image instead of ch2bet."""
import os
import re
from pathlib import Path

import nibabel as nib
import numpy as np
import pytest

from conftest import spheres

DOC = Path(__file__).resolve().parents[2] / "docs" / "python.md"


def test_the_docs_example_runs_and_writes_its_files(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    code = re.search(r"```python\n(.*?)```", DOC.read_text(), re.S).group(1)
    f = tmp_path / "in.nii.gz"
    nib.save(nib.Nifti1Image(spheres(36), np.diag([1.0, 1.0, 1.0, 1.0])), f)
    assert "/usr/share/mricron/templates/ch2bet.nii.gz" in code
    code = code.replace("/usr/share/mricron/templates/ch2bet.nii.gz", str(f))
    monkeypatch.chdir(tmp_path)
    exec(compile(code, str(DOC), "exec"), {})
    for out in ("labels.nii.gz", "brain.vtu", "brain_cut.png"):
        assert (tmp_path / out).stat().st_size > 0, out
    import meshio
    assert len(meshio.read(tmp_path / "brain.vtu").cells[0].data) > 0
