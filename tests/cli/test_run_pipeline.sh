#!/usr/bin/env bash
# hewmesh run on a small generated volume: every output is produced, report.json validates against the
# schema, nibabel reads the labels and meshio the meshes; --adaptive gives valid octree meshes with fewer
# tets; --from mesh reuses the labels; a bad input names
# its stage and exits 2 while keeping the finished stages' files.
set -euo pipefail
source "$(dirname "$0")/lib.sh"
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
# The run's --flow (gho) smooths the hex interfaces too, while meshing: they moved, got smoother, and the
# hex mesh kept its bounds and volumes.
hs = st["smooth_hex"]
assert hs["flow"] == "gho" and hs["steps"] == 5 and hs["inverted"] == 0, hs
assert hs["hex_moved_rms"] > 0 and hs["interface_angle_after"] < hs["interface_angle_before"], hs
assert hs["max_relative_volume_change"] < 0.02, hs
assert st["mesh_hex"]["scaled_jacobian_min"] >= 0.3 and st["mesh_hex"]["condition_max"] <= 10, st["mesh_hex"]
print("report valid;", st["final_tet"]["elements"], "tets,", st["mesh_hex"]["elements"], "hexes")
PY

# --adaptive: the same labels meshed on octrees (tets on a 2:1 voxel octree, hexes by the 2:1 octree of
# sheets), smoothed and improved like the uniform meshes; fewer tets than the uniform run, valid, reported.
mkdir -p outa && cp out/labels.nii.gz outa/
"$hewmesh" --device cpu run phantom.nii.gz -o outa --from mesh --mesh-step 1 --steps 5 --adaptive 2> adaptive.log || { cat adaptive.log; exit 1; }
"$py" - "$src/tools/schema/run_report.schema.json" <<'PY'
import json, sys, jsonschema, meshio
jsonschema.validate(json.load(open("outa/report.json")), json.load(open(sys.argv[1])))
a = json.load(open("outa/report.json"))
u = json.load(open("out/report.json"))
assert a["parameters"]["adaptive"] is True and u["parameters"]["adaptive"] is False
sa, su = a["stages"], u["stages"]
assert sum(sa["mesh_tet"]["adaptive"]["cells_per_level"][1:]) > 0, sa["mesh_tet"]["adaptive"]  # leaves coarser than a voxel
assert sa["mesh_tet"]["elements"] < su["mesh_tet"]["elements"], (sa["mesh_tet"]["elements"], su["mesh_tet"]["elements"])
assert sa["mesh_hex"]["adaptive"]["scheme"] == "octree", sa["mesh_hex"]
assert sa["final_tet"]["inverted"] == 0 and sa["mesh_hex"]["inverted"] == 0
assert sa["mesh_hex"]["scaled_jacobian_min"] >= 0.3 and sa["mesh_hex"]["condition_max"] <= 10, sa["mesh_hex"]
assert sa["mesh_hex"]["volume_deviation_max_percent"] < 3, sa["mesh_hex"]
for f, kind in (("outa/tet.vtu", "tetra"), ("outa/hex.vtu", "hexahedron")):
    m = meshio.read(f)
    assert any(c.type == kind and len(c.data) > 500 for c in m.cells), f
print("adaptive:", sa["final_tet"]["elements"], "tets (uniform", su["final_tet"]["elements"], "),", sa["mesh_hex"]["elements"], "hexes")
PY

# Resume from the mesh stage: labels are reused, not recomputed.
"$hewmesh" --device cpu run phantom.nii.gz -o out --from mesh --mesh tet --flow none --improve off 2> resume.log
grep -q '"reused": "labels.nii.gz"' out/report.json || { echo "--from mesh did not reuse the labels"; exit 1; }

# Pictures: with the viewer built and a Vulkan device (lavapipe), the report's pictures are the viewer's
# renders: slices with labels, the tet mesh cut open (material, dihedral) and the hex mesh by scaled
# Jacobian. Resuming from the mesh stage without smoothing or improvement writes no tet_raw.vtu (it would
# equal tet.vtu).
mkdir -p out2 && cp out/labels.nii.gz out2/
"$hewmesh" run phantom.nii.gz -o out2 --from mesh --mesh-step 1 --flow none --improve off 2> pictures.log || { cat pictures.log; exit 1; }
[[ ! -e out2/tet_raw.vtu ]] || { echo "tet_raw.vtu written although no stage changes the mesh"; exit 1; }
viewer_built=0; [[ -x "$(dirname "$hewmesh")/hewmesh-view" ]] && viewer_built=1
have_vulkan=0; "$hewmesh" info 2>/dev/null | grep -qi "chosen" && have_vulkan=1
"$py" - "$viewer_built$have_vulkan" <<'PY'
import json, sys
report = json.load(open("out2/report.json"))
files = [p["file"] for p in report["pictures"]]
for f in files:
    data = open("out2/" + f, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 1000, f
expected = {"labels_axial.png", "labels_coronal.png", "labels_sagittal.png"}
if sys.argv[1] == "11":
    expected |= {"tet_cut.png", "tet_dihedral.png", "hex_scaled_jacobian.png"}
assert expected <= set(files), (files, sys.argv[1])
print("pictures:", files)
PY

# Live mode under Xvfb: the window follows the job and closes when it ends (--view-close); without a
# display, --view fails at once with one line, exit 3, before any stage runs.
if [[ $viewer_built == 1 && $have_vulkan == 1 ]] && command -v xvfb-run > /dev/null; then
  mkdir -p live && cp out/labels.nii.gz live/
  xvfb-run -a -s "-screen 0 1280x1024x24" "$hewmesh" run phantom.nii.gz -o live --from mesh --mesh-step 1 \
      --flow none --improve off --view --view-close 2> live.log || { echo "live run failed"; cat live.log; exit 1; }
  [[ -s live/tet.vtu && -s live/hex.vtu && -s live/report.json ]] || { echo "live run outputs missing"; ls live; exit 1; }
  set +e
  env -u DISPLAY -u WAYLAND_DISPLAY "$hewmesh" run phantom.nii.gz -o nodisplay --view 2> nodisplay.log
  rc=$?
  set -e
  [[ $rc -eq 3 ]] || { echo "--view without a display: expected exit 3, got $rc"; cat nodisplay.log; exit 1; }
  grep -qi "display" nodisplay.log || { echo "--view without a display: unclear message"; cat nodisplay.log; exit 1; }
  [[ ! -e nodisplay/labels.nii.gz ]] || { echo "--view without a display still ran the job"; exit 1; }
fi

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
