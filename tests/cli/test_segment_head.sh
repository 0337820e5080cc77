#!/bin/bash
# hewmesh segment --head and run --head on a generated head (nested ellipsoids scalp, skull, CSF, GM, WM,
# an eye pair and an air cavity in the face; 2 mm voxels) as a T1 and as a CT: the tissues, a closed skull,
# no forbidden contact in the labels or in the meshes, SimNIBS tags in the .msh, the report's sections;
# a brain-extracted T1 (ch2bet, when installed) recognised; bad options refused with exit code 2.
set -u
source "$(dirname "$0")/lib.sh"
needs_python numpy nibabel
"$PY" - <<'PY' || fail "python could not write the test volumes"
import numpy as np, nibabel as nib
i, j, k = np.meshgrid(np.arange(96), np.arange(110), np.arange(96), indexing="ij")
x, y, z = 2.0 * i + 1 - 96, 2.0 * j + 1 - 110, 2.0 * k + 1 - 116
def rad(x, y, z, s): return np.sqrt(x * x / (55 * s) ** 2 + y * y / (68 * s) ** 2 + z * z / (50 * s) ** 2)
def ball(cx, cy, cz, r): return (x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2 < r * r
l = np.zeros(x.shape, np.uint8)
l[(rad(x, y, z, 1.46) < 1) | ((y > 0) & (z < -20) & (rad(x, y, z + 25, 1.55) < 1))] = 1
for lab, s in ((2, 1.34), (3, 1.2), (4, 1.1), (5, 0.8)): l[rad(x, y, z, s) < 1] = lab
l[ball(-31, 78, -50, 11) | ball(31, 78, -50, 11)] = 6
l[ball(0, 55, -80, 8)] = 7
rng = np.random.default_rng(5)
aff = np.diag([2.0, 2.0, 2.0, 1.0])
t1 = np.abs(np.array([0, 130, 12, 45, 105, 145, 45, 4.0])[l] + rng.normal(0, 4, l.shape))
ct = np.array([-1000, 40, 1100, 8, 40, 28, 10, -900.0])[l] + rng.normal(0, 5, l.shape)
nib.save(nib.Nifti1Image(t1.astype(np.float32), aff), "t1.nii.gz")
nib.save(nib.Nifti1Image(ct.astype(np.int16), aff), "ct.nii.gz")
nib.save(nib.Nifti1Image(l, aff), "truth.nii.gz")
PY
for m in t1 ct; do
  "$BIN" --device cpu segment --head $m.nii.gz -o $m-labels.nii.gz --report $m.json 2> $m.log || { cat $m.log; fail "segment --head $m exited $?"; }
  grep -q "skull closed" $m.log || { cat $m.log; fail "$m: the log does not say the skull is closed"; }
done
"$PY" - <<'PY' || fail "segment --head: labels or report wrong"
import json, numpy as np, nibabel as nib
truth = np.asarray(nib.load("truth.nii.gz").dataobj)
def dice(a, b, l): return 2 * np.sum((a == l) & (b == l)) / max(1, np.sum(a == l) + np.sum(b == l))
for m, want in (("t1", {1: .85, 2: .75, 4: .8, 5: .9}), ("ct", {1: .85, 2: .9, 7: .6})):
    lab = np.asarray(nib.load(f"{m}-labels.nii.gz").dataobj)
    r = json.load(open(f"{m}.json"))
    assert r["modality"] == m and r["modality_detected"], (m, r["modality"])
    assert r["topology"]["skull_closed"] and r["topology"]["forbidden_after"] == [], (m, r["topology"])
    assert [t["name"] for t in r["tissues"]] == ["background", "scalp", "skull", "CSF", "GM", "WM", "eyes", "air"]
    for l, d in want.items():
        assert dice(lab, truth, l) > d, (m, l, dice(lab, truth, l))
PY
# run --head: labels, tet and hex meshes, tissue table with SimNIBS tags, contacts in the meshes.
"$BIN" --device cpu run --head t1.nii.gz -o out --steps 20 --formats msh --tags simnibs -q > run.log 2>&1 || { cat run.log; fail "run --head exited $?"; }
for f in labels.nii.gz tet.vtu hex.vtu tet.msh hex.msh report.json report.html; do [ -s out/$f ] || fail "run --head: no $f"; done
"$PY" - <<'PY' || fail "run --head: report wrong"
import json
r = json.load(open("out/report.json"))
names = {t["name"]: t for t in r["tissues"]}
for n, tag in (("scalp", 5), ("skull", 4), ("CSF", 3), ("GM", 2), ("WM", 1)):
    assert names[n]["simnibs"] == tag, (n, names[n])
assert "air" not in names or names["air"]["voxels"] == 0, names.get("air")  # SimNIBS leaves air out
assert r["head"]["topology"]["skull_closed"]
for mesh in ("tet", "hex"):
    c = r["head_mesh_contacts"][mesh]
    assert c["contacts"] and c["forbidden"] == [], (mesh, c)
assert r["parameters"]["head"] == "closed"
# The meshing grid (the auto step on this 2 mm head: 2, 4 mm cells, the nearest to 3 mm) after the rules,
# balanced back towards the labels' volumes; the meshes are made of that grid.
assert r["parameters"]["mesh_step"] == "auto", r["parameters"]
assert r["stages"]["mesh_grid"]["step"] == 2 and r["stages"]["mesh_grid"]["step_auto"], r["stages"]["mesh_grid"]
b = r["stages"]["mesh_grid"]["volume_balance"]
# The tissues' misplaced volume falls (a push can leave one tissue a little further off: here the CSF,
# whose one-cell shell is more than twice its voxels, gains a few cells while grey matter gets many back).
miss = lambda k: sum(abs(t[k] - t["source_mm3"]) for t in b["tissues"] if t["label"] != 0)
assert b["flips"] > 0 and miss("after_mm3") < miss("before_mm3"), b
after = {t["label"]: t["after_mm3"] for t in b["tissues"]}
for lab, m in r["stages"]["final_tet"]["materials"].items():
    assert abs(m["grid_voxel_volume"] - after[int(lab)]) <= 1e-9 * after[int(lab)], (lab, m, after)
    # The flow takes each tissue from its grid volume towards the labels' (up to 10% of the grid's).
    g, want, got = m["grid_voxel_volume"], m["voxel_volume"], m["volume"]
    assert abs(got - want) <= abs(g - want) + 1e-3 * g, (lab, m)
    assert abs(got - want) <= max(0.01 * want, abs(g - want) - 0.09 * g), (lab, m)
PY
# run --head --from mesh reuses the head labels with their tissue table (SimNIBS tags need the names).
mkdir -p again && cp out/labels.nii.gz again/
"$BIN" --device cpu run --head t1.nii.gz -o again --from mesh --mesh hex --flow none --formats msh --tags simnibs -q > again.log 2>&1 ||
  { cat again.log; fail "run --head --from mesh exited $?"; }
"$BIN" check again/hex.msh --forbid head-simnibs > again-check.log 2>&1 || { cat again-check.log; fail "run --head --from mesh: forbidden contacts"; }
# hewmesh check --forbid: the head's rules on the SimNIBS-numbered mesh files hold; a contact that does occur fails.
for f in tet hex; do
  "$BIN" check out/$f.vtu --forbid head-simnibs --no-intersections > chk.log 2>&1 || { cat chk.log; fail "check --forbid head-simnibs $f exited $?"; }
  grep -q "no forbidden contact" chk.log || fail "check --forbid: no verdict line"
done
"$BIN" check out/tet.vtu --forbid scalp:outside,5:outside --no-intersections > chk.log 2>&1; [ $? -eq 2 ] || fail "check --forbid 5:outside should exit 2"
grep -q "forbidden contact 5:outside" chk.log || fail "check --forbid: the contact is not named"
"$BIN" check out/tet.vtu --forbid GM-skull 2> bad.log; [ $? -eq 2 ] || fail "--forbid GM-skull should exit 2"
grep -q '\$PhysicalNames' out/tet.msh && grep -q '"WM"' out/tet.msh || fail "tet.msh does not name the tissues"
# A brain-extracted T1 is recognised and gets CSF, GM and WM only.
ch2=/usr/share/mricron/templates/ch2bet.nii.gz
if [ -f $ch2 ]; then
  "$BIN" --device cpu segment --head $ch2 -o ch2.nii.gz --report ch2.json 2> ch2.log || fail "segment --head ch2bet exited $?"
  grep -q "brain-extracted" ch2.log || { cat ch2.log; fail "ch2bet: no brain-extracted note"; }
  "$PY" -c "import json; r=json.load(open('ch2.json')); assert r['brain_extracted'] and r['tissues'][1]['voxels'] == 0, r['tissues']" \
    || fail "ch2bet: should be brain-extracted with no scalp"
fi
# Bad options: one line, exit code 2.
"$BIN" segment --head t1.nii.gz -o x.nii.gz --modality pet 2> bad.log; [ $? -eq 2 ] || fail "--modality pet should exit 2"
"$BIN" segment --head t1.nii.gz -o x.nii.gz --mask truth.nii.gz 2> bad.log; [ $? -eq 2 ] || fail "--head --mask should exit 2"
"$BIN" run t1.nii.gz -o bad --allow-openings 2> bad.log; [ $? -eq 2 ] || fail "--allow-openings without --head should exit 2"
echo "PASS"
