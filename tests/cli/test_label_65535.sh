#!/usr/bin/env bash
set -uo pipefail
# Every label 0..65535 is a usable material: the same two nested tissues numbered {1, 2} and {1, 65535}
# must give the same mesh, smoothed and improved (mesh --flow gho --improve on; smooth then improve: the
# improver's volume restoration names the mesh's outside by a material number) to the same vertices,
# per-material volumes and counts.
source "$(dirname "$0")/lib.sh"
needs_python numpy nibabel

"$py" - <<'PY'
import numpy as np, nibabel as nib
n = 24; z, y, x = np.mgrid[0:n, 0:n, 0:n]
r = np.sqrt((x - 11.5) ** 2 + (y - 11.5) ** 2 + (z - 11.5) ** 2) + 1.5 * np.sin(x / 3.0) * np.cos(y / 4.0)
for top in (2, 65535):
    lab = np.where(r < 5, top, np.where(r < 10, 1, 0)).astype(np.uint16)
    nib.save(nib.Nifti1Image(lab, np.eye(4)), f"labels_{top}.nii.gz")
PY

for top in 2 65535; do
  "$hewmesh" -q mesh "labels_$top.nii.gz" -o "raw_$top.vtu" || fail "mesh labels_$top"
  "$hewmesh" -q mesh "labels_$top.nii.gz" -o "mesh_$top.vtu" --flow gho --improve on || fail "mesh --improve on labels_$top"
  "$hewmesh" -q smooth "raw_$top.vtu" -o "smooth_$top.vtu" --flow gho || fail "smooth raw_$top.vtu"
  "$hewmesh" -q improve "smooth_$top.vtu" -o "improved_$top.vtu" --max-passes 3 || fail "improve smooth_$top.vtu"
  for f in raw mesh smooth improved; do
    "$hewmesh" quality --json "${f}_$top.vtu" > "q_${f}_$top.json" || fail "quality ${f}_$top.vtu"
  done
done
# The same vertices, to the bit (only the material numbers differ).
for f in raw mesh smooth improved; do
  cmp -s <(sed -n '/<Points>/,/<\/Points>/p' "${f}_2.vtu") <(sed -n '/<Points>/,/<\/Points>/p' "${f}_65535.vtu") ||
    fail "$f: the vertices with material 65535 differ from those with material 2"
done
"$py" - <<'PY' || fail "the meshes with material 65535 differ from those with material 2"
import json, sys
bad = 0
for f in ("raw", "mesh", "smooth", "improved"):
    a = json.load(open(f"q_{f}_2.json")); b = json.load(open(f"q_{f}_65535.json"))
    ma = {int(k): m for k, m in a["materials"].items()}; mb = {int(k): m for k, m in b["materials"].items()}
    if sorted(ma) != [1, 2] or sorted(mb) != [1, 65535]:
        print(f"{f}: materials {sorted(ma)} and {sorted(mb)}"); bad += 1; continue
    for x, y in ((1, 1), (2, 65535)):
        va, vb = ma[x]["volume"], mb[y]["volume"]
        if ma[x]["elements"] != mb[y]["elements"] or abs(va - vb) > 1e-9 * max(1.0, abs(va)):
            print(f"{f}: material {x}: {ma[x]['elements']} tets, {va} mm3; as {y}: {mb[y]['elements']} tets, {vb} mm3"); bad += 1
    print(f"{f}: materials {sorted(mb)}: same counts and volumes as {sorted(ma)}")
sys.exit(1 if bad else 0)
PY
echo OK
