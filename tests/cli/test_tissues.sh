#!/bin/bash
# Labels from another tool, end to end: a FreeSurfer-style label volume (2/41 white matter, 3/42 cortex,
# 24 CSF) merged by a FreeSurfer colour table subset meshes with the tissues' names in every format
# (meshio reads them from .vtu, .msh, .mesh and .inp; gmsh opens the .msh and lists them), through
# `hewmesh mesh` (tets and hexes) and `hewmesh run --labels`; three generated probability maps (3D files
# and one 4D file) give the arg-max labels and mesh; --tags simnibs numbers as SimNIBS does; bad tables,
# unlisted labels and bad maps exit 2 with one line naming the file (and line).
# Usage: test_tissues.sh HEWMESH SOURCE_DIR WORK_DIR
set -u
source "$(dirname "$0")/lib.sh"
"$PY" -c "import nibabel, meshio" 2>/dev/null || { echo "SKIP: python3-nibabel and python3-meshio are needed"; exit 77; }

# A head-like ball as FreeSurfer labels it (left/right hemispheres apart), and three probability maps
# of the same tissues (smooth shells whose largest value picks the tissue; outside everything is < 0.5).
"$PY" - <<'PYEOF' || fail "cannot generate inputs"
import numpy as np, nibabel as nib
n = 28
x, y, z = np.meshgrid(np.arange(n), np.arange(n), np.arange(n), indexing="ij")
r = np.sqrt((x - 13.5) ** 2 + (y - 13.5) ** 2 + (z - 13.5) ** 2)
left = x < 14
lab = np.zeros((n, n, n), np.uint8)
lab[r < 12] = 24
lab[(r < 9.5) & left] = 3
lab[(r < 9.5) & ~left] = 42
lab[(r < 6.5) & left] = 2
lab[(r < 6.5) & ~left] = 41
aff = np.diag([1.0, 1.0, 1.0, 1.0])
nib.save(nib.Nifti1Image(lab, aff), "aseg.nii.gz")
lab2 = lab.copy(); lab2[13, 13, 13] = 77
nib.save(nib.Nifti1Image(lab2, aff), "aseg_extra.nii.gz")
wm = np.clip(1.2 - r / 6.5 * 0.7, 0, 1).astype(np.float32)
gm = (np.clip(1.0 - np.abs(r - 8.0) / 3.0, 0, 1) * 0.9).astype(np.float32)
csf = (np.clip(1.0 - np.abs(r - 10.75) / 2.0, 0, 1) * 0.8).astype(np.float32)
for name, m in (("wm", wm), ("gm", gm), ("csf", csf)):
    nib.save(nib.Nifti1Image(m.astype(np.float32), aff), f"p_{name}.nii.gz")
nib.save(nib.Nifti1Image(np.stack([csf, gm, wm], axis=-1).astype(np.float32), aff), "p_all.nii.gz")
nib.save(nib.Nifti1Image((wm * 255).astype(np.float32), aff), "p_unscaled.nii.gz")
best = np.argmax(np.stack([csf, gm, wm]), axis=0) + 1
best[np.max(np.stack([csf, gm, wm]), axis=0) < 0.5] = 0
open("expected_counts.txt", "w").write(" ".join(str(int((best == k).sum())) for k in (1, 2, 3)))
PYEOF

cat > lut.txt <<'EOF'
#No. Label Name:                R   G   B   A
0   Unknown                      0   0   0   0
2   Left-Cerebral-White-Matter   245 245 245 0
41  Right-Cerebral-White-Matter  245 245 245 0
3   Left-Cerebral-Cortex         205 62  78  0
42  Right-Cerebral-Cortex        205 62  78  0
24  CSF                          60  60  60  0
# the merges: hewmesh rows among the colour table's
1 WM merge: 2, 41
2000 GM merge: Left-Cerebral-Cortex, Right-Cerebral-Cortex
EOF

# ---- hewmesh mesh: names in every format ------------------------------------------------------------
for f in m.vtu m.msh m.mesh m.inp; do
  "$HEWMESH" mesh aseg.nii.gz --tissues lut.txt -o "$f" --report "r_$f.json" || fail "mesh -o $f exited $?"
done
cat > read.py <<'PYEOF'
import sys, collections, meshio
m = meshio.read(sys.argv[1])
kind = sys.argv[2]
if kind == "sets":
    names = sorted(k for k in m.cell_sets if not k.startswith("MAT_") and "_S" not in k)
    print(" ".join(names))
elif kind == "medit":
    text = open(sys.argv[1]).read()
    print(" ".join(l.split(None, 2)[2] for l in text.splitlines() if l.startswith("#   ")))
else:
    vols = sorted(k for k, v in m.field_data.items() if int(v.ravel()[1]) == 3)
    surfs = sorted(k for k, v in m.field_data.items() if int(v.ravel()[1]) == 2)
    cells = collections.Counter(c.type for c in m.cells for _ in c.data)
    print(" ".join(vols), "/", " ".join(surfs), "/", cells.get("tetra", 0), cells.get("triangle", 0) > 0)
PYEOF
got=$("$PY" read.py m.vtu fields 2>/dev/null | tail -1)
[[ $got == "CSF GM WM / "* ]] || fail ".vtu field data: $got"
got=$("$PY" read.py m.msh fields 2>/dev/null | tail -1)
[[ $got == "CSF GM WM / CSF|GM CSF|outside WM|GM / "*" True" ]] || fail ".msh physical names: $got"
got=$("$PY" read.py m.mesh medit 2>/dev/null | tail -1)
[ "$got" = "WM CSF GM WM|GM CSF|GM CSF|outside" ] || fail ".mesh comment table: $got"
"$PY" -c "import meshio; meshio.read('m.mesh')" 2>/dev/null || fail "meshio cannot read the named .mesh"
got=$("$PY" read.py m.inp sets 2>/dev/null | tail -1)
[ "$got" = "CSF GM WM" ] || fail ".inp element sets: $got"
grep -q "^\*Surface, type=ELEMENT, name=WM_TO_GM$" m.inp || fail ".inp has no WM_TO_GM surface"
"$PY" - <<'PYEOF' || fail "report tissues"
import json
r = json.load(open("r_m.msh.json"))
t = {x["name"]: x for x in r["tissues"]}
assert t["WM"]["sources"] == [2, 41] and t["GM"]["sources"] == [3, 42] and t["CSF"]["sources"] == [24], t
assert t["WM"]["simnibs"] == 1 and t["GM"]["label"] == 2000, t
assert r["materials"]["1"]["name"] == "WM" and r["materials"]["2000"]["name"] == "GM", r["materials"]
for m in r["materials"].values():
    assert abs(m["volume"] - m["voxel_volume"]) < 1e-6 * m["voxel_volume"], m
PYEOF
if command -v gmsh >/dev/null; then
  gmsh -0 m.msh -format msh41 -o gmsh_out.msh > gmsh.log 2>&1 || fail "gmsh cannot open m.msh: $(tail -3 gmsh.log)"
  for n in '3 1 "WM"' '3 2000 "GM"' '3 24 "CSF"' '2 1 "WM|GM"' '2 2 "CSF|GM"' '2 3 "CSF|outside"'; do
    grep -qF "$n" gmsh_out.msh || fail "gmsh does not list $n"
  done
fi

# Hexes too; SimNIBS numbering (WM 1, GM 2, CSF 3; surfaces 1001, 1002, 1003) in Gmsh 4.1 and 2.2.
"$HEWMESH" mesh aseg.nii.gz --tissues lut.txt --type hex -o h.msh || fail "hex mesh exited $?"
got=$("$PY" -c "import meshio; m = meshio.read('h.msh'); print(sorted(m.field_data), sorted({c.type for c in m.cells}))" 2>/dev/null | tail -1)
[[ $got == *"'WM|GM'"*"'hexahedron', 'quad'"* ]] || fail "hex .msh: $got"
for v in 4.1 2.2; do
  "$HEWMESH" mesh aseg.nii.gz --tissues lut.txt --tags simnibs --msh-version $v -o "s$v.msh" || fail "--tags simnibs $v exited $?"
  got=$("$PY" -c "
import meshio, collections
m = meshio.read('s$v.msh')
tags = collections.defaultdict(set)
for c, t in zip(m.cells, m.cell_data['gmsh:physical']):
    tags[c.type] |= set(int(x) for x in t)
print(sorted(tags['tetra']), sorted(tags['triangle']))" 2>/dev/null | tail -1)
  [ "$got" = "[1, 2, 3] [1001, 1002, 1003]" ] || fail "SimNIBS tags in Gmsh $v: $got"
done
head -4 s2.2.msh | tr '\n' ' ' | grep -q '^\$MeshFormat 2.2 0 8 \$EndMeshFormat \$Nodes ' || fail "2.2 layout"

# ---- errors: one line, exit 2, naming the file and line -----------------------------------------------
printf '1 WM\n2 GM 256 0 0 0\n' > bad_colour.txt
out=$("$HEWMESH" mesh aseg.nii.gz --tissues bad_colour.txt -o x.msh 2>&1); rc=$?
[ $rc -eq 2 ] && [[ $out == *"bad_colour.txt: line 2: red 256 is outside 0..255"* ]] || fail "bad colour: rc=$rc $out"
printf '1 WM merge: 2,41\n1 GM merge: 3,42\n' > dup.txt
out=$("$HEWMESH" mesh aseg.nii.gz --tissues dup.txt -o x.msh 2>&1); rc=$?
[ $rc -eq 2 ] && [[ $out == *"dup.txt: line 2: label 1 is defined twice (also at line 1)"* ]] || fail "duplicate: rc=$rc $out"
printf '1 WM merge: 2,41\n2 GM merge: Cortex\n' > unknown.txt
out=$("$HEWMESH" mesh aseg.nii.gz --tissues unknown.txt -o x.msh 2>&1); rc=$?
[ $rc -eq 2 ] && [[ $out == *"unknown.txt: line 2: merge: 'Cortex' names no row"* ]] || fail "unknown merge: rc=$rc $out"
out=$("$HEWMESH" mesh aseg_extra.nii.gz --tissues lut.txt -o x.msh 2>&1); rc=$?
[ $rc -eq 2 ] && [[ $out == *"aseg_extra.nii.gz: label 77 (1 voxels) is not in the tissue table lut.txt"* ]] || fail "unlisted: rc=$rc $out"
[ -e x.msh ] && fail "x.msh written after an error"
"$HEWMESH" mesh aseg_extra.nii.gz --tissues lut.txt --unlisted background -o x.msh || fail "--unlisted background exited $?"

# ---- probability maps ---------------------------------------------------------------------------------
expected=$(cat expected_counts.txt)
"$HEWMESH" mesh --prob CSF=p_csf.nii.gz,GM=p_gm.nii.gz,WM=p_wm.nii.gz -o p.msh --report rp.json || fail "--prob 3D exited $?"
printf '1 CSF\n2 GM\n3 WM\n' > three.txt
"$HEWMESH" mesh --prob p_all.nii.gz --tissues three.txt -o p4.vtu --report rp4.json || fail "--prob 4D exited $?"
for r in rp.json rp4.json; do
  got=$("$PY" -c "import json; r = json.load(open('$r')); print(' '.join(str(v) for v in r['labels_from']['map_voxels']))")
  [ "$got" = "$expected" ] || fail "$r: arg-max voxels $got, expected $expected"
done
got=$("$PY" -c "import meshio; print(sorted(meshio.read('p.msh').field_data))" 2>/dev/null | tail -1)
[[ $got == *"'CSF'"*"'GM'"*"'WM'"* ]] || fail "--prob names: $got"
out=$("$HEWMESH" mesh --prob p_all.nii.gz -o x.vtu 2>&1); rc=$?
[ $rc -eq 2 ] && [[ $out == *"needs --tissues"* ]] || fail "4D without a table: rc=$rc $out"
printf '1 CSF\n2 GM\n' > two.txt
out=$("$HEWMESH" mesh --prob p_all.nii.gz --tissues two.txt -o x.vtu 2>&1); rc=$?
[ $rc -eq 2 ] && [[ $out == *"3 volumes but the tissue table two.txt has 2 tissues"* ]] || fail "count mismatch: rc=$rc $out"
out=$("$HEWMESH" mesh --prob WM=p_unscaled.nii.gz,GM=p_gm.nii.gz -o x.vtu 2>&1); rc=$?
[ $rc -eq 2 ] && [[ $out == *"p_unscaled.nii.gz: values 0..255; expected probabilities in 0..1"* ]] || fail "unscaled map: rc=$rc $out"

# ---- hewmesh run from another tool's labels: names in every format, the report's tissues ------------
"$HEWMESH" run --labels aseg.nii.gz --tissues lut.txt --mesh-step 1 --formats msh,mesh,inp --steps 5 -o run > run.log 2>&1 \
  || fail "run --labels exited $?: $(tail -3 run.log)"
for f in tet.vtu tet.msh tet.mesh tet.inp hex.vtu hex.msh hex.mesh hex.inp labels.nii.gz report.json report.html; do
  [ -s "run/$f" ] || fail "run: no $f"
done
got=$("$PY" read.py run/tet.msh fields 2>/dev/null | tail -1)
[[ $got == "CSF GM WM / CSF|GM CSF|outside WM|GM / "* ]] || fail "run tet.msh: $got"
got=$("$PY" read.py run/hex.vtu fields 2>/dev/null | tail -1)
[[ $got == "CSF GM WM / "* ]] || fail "run hex.vtu: $got"
"$PY" - <<'PYEOF' || fail "run report"
import json, nibabel as nib, numpy as np
r = json.load(open("run/report.json"))
assert r["parameters"]["from"] == "mesh" and r["parameters"]["tissues"] == "lut.txt", r["parameters"]
names = [t["name"] for t in r["tissues"]]
assert names == ["Unknown", "WM", "CSF", "GM"], names
assert r["stages"]["segment"]["reused"] == "aseg.nii.gz", r["stages"]["segment"]
lab = np.asarray(nib.load("run/labels.nii.gz").dataobj)
assert sorted(np.unique(lab).tolist()) == [0, 1, 24, 2000], np.unique(lab)
html = open("run/report.html").read()
assert all(n in html for n in ("WM", "GM", "CSF")), "names missing in report.html"
PYEOF
echo "PASS"
