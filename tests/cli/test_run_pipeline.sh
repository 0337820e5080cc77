#!/usr/bin/env bash
# hewmesh run on a small generated volume: every output is produced, report.json validates against the
# schema, nibabel reads the labels and meshio the meshes; --from mesh reuses the labels; a bad input names
# its stage and exits 2 while keeping the finished stages' files.
set -euo pipefail
hewmesh=$1; src=$2; work=$3
py=${HEWMESH_PYTHON:-/usr/bin/python3}
rm -rf "$work"; mkdir -p "$work"; cd "$work"
"$py" -c 'import nibabel, meshio, jsonschema, numpy' 2>/dev/null || { echo "SKIPPED: needs python3-nibabel, python3-meshio, python3-jsonschema"; exit 77; }

# Three nested tissues (bright core, mid shell, dark shell) with noise, 28^3 voxels of 1.5 mm.
"$py" - <<'PY'
import numpy as np, nibabel as nib
n = 28; z, y, x = np.mgrid[0:n, 0:n, 0:n]
r = np.sqrt((x - 13.5) ** 2 + (y - 13.5) ** 2 + (z - 13.5) ** 2)
img = np.where(r < 6, 150.0, np.where(r < 9, 100.0, np.where(r < 12, 50.0, 0.0)))
img += np.random.default_rng(1).normal(0, 4, img.shape) * (r < 12)
aff = np.diag([1.5, 1.5, 1.5, 1.0]); aff[:3, 3] = [-20, -20, -20]
nib.save(nib.Nifti1Image(img.astype(np.float32).transpose(2, 1, 0), aff), "phantom.nii.gz")
PY

"$hewmesh" --device cpu run phantom.nii.gz -o out --mesh-step 1 --steps 5 --formats msh,mesh,inp 2> run.log || { cat run.log; exit 1; }
for f in labels.nii.gz tet_raw.vtu tet.vtu tet.msh tet.mesh tet.inp hex.vtu hex.msh report.json report.html \
         labels_axial.png labels_coronal.png labels_sagittal.png; do
  [[ -s out/$f ]] || { echo "missing output $f"; ls out; exit 1; }
done

"$py" - "$src/tools/schema/run_report.schema.json" <<'PY'
import json, sys, jsonschema, nibabel as nib, numpy as np, meshio
schema = json.load(open(sys.argv[1]))
report = json.load(open("out/report.json"))
jsonschema.validate(report, schema)
lab = nib.load("out/labels.nii.gz")
a = np.asarray(lab.dataobj)
assert a.shape == (28, 28, 28), a.shape
expected = np.diag([1.5, 1.5, 1.5, 1.0]); expected[:3, 3] = -20
assert np.allclose(lab.affine, expected), lab.affine
assert sorted(np.unique(a)) == [0, 1, 2, 3], np.unique(a)
# The core (brightest) is label 3 and fills about the voxels with r < 6.
assert a[14, 14, 14] == 3 and a[0, 0, 0] == 0
for f, kind in (("out/tet.vtu", "tetra"), ("out/tet.msh", "tetra"), ("out/hex.vtu", "hexahedron")):
    m = meshio.read(f)
    cells = [c for c in m.cells if c.type == kind]
    assert cells and len(cells[0].data) > 1000, (f, [c.type for c in m.cells])
    assert m.points.min() > -25 and m.points.max() < 25, f
st = report["stages"]
assert st["mesh_tet"]["inverted"] == 0 and st["final_tet"]["inverted"] == 0 and st["mesh_hex"]["inverted"] == 0
assert st["smooth"]["max_relative_volume_change"] < 0.01
print("report valid;", st["final_tet"]["elements"], "tets,", st["mesh_hex"]["elements"], "hexes")
PY

# Resume from the mesh stage: labels are reused, not recomputed.
"$hewmesh" --device cpu run phantom.nii.gz -o out --from mesh --mesh tet --flow none --improve off 2> resume.log
grep -q '"reused": "labels.nii.gz"' out/report.json || { echo "--from mesh did not reuse the labels"; exit 1; }

# A bad stage input: --from mesh with a labels file of another grid names the stage, exits 2, keeps files.
mkdir -p bad && cp phantom.nii.gz bad/ && "$py" -c "
import nibabel as nib, numpy as np
nib.save(nib.Nifti1Image(np.zeros((5,5,5), np.uint8), np.eye(4)), 'bad/labels.nii.gz')"
set +e
"$hewmesh" --device cpu run bad/phantom.nii.gz -o bad --from mesh 2> bad.log
rc=$?
set -e
[[ $rc -eq 2 ]] || { echo "expected exit 2, got $rc"; cat bad.log; exit 1; }
grep -q "stage segment:" bad.log || { echo "error does not name the stage"; cat bad.log; exit 1; }
[[ -s bad/labels.nii.gz ]] || { echo "the existing labels were lost"; exit 1; }
echo "pipeline test passed"
