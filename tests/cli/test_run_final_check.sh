#!/bin/bash
# hewmesh run's final tet check tests surface intersections: a run whose tet mesh overlaps itself (two
# tets pushed into each other, every tet positive, so only the intersection search sees it) exits non-zero
# with one line naming the count and the place, and writes no tet.vtu; a clean run reports 0 pairs in
# report.json (stages.final_tet.surface_intersections).
# Usage: test_run_final_check.sh HEWMESH SOURCE_DIR WORK_DIR
set -u
source "$(dirname "$0")/lib.sh"
needs_python meshio numpy

"$PY" - <<'PYEOF' || fail "cannot generate labels"
b = bytearray()
for z in range(8):
    for y in range(8):
        for x in range(8):
            b.append(1 if 2 <= x < 6 and 2 <= y < 6 and 2 <= z < 6 else 0)
open("labels.raw", "wb").write(b)
PYEOF
"$HEWMESH" -q convert labels.raw --dims 8,8,8 --type uint8 labels.nii.gz || fail "convert exited $?"
"$HEWMESH" -q run --labels labels.nii.gz -o out --mesh tet --flow none --improve off > run1.txt 2>&1 ||
  fail "clean run exited $?: $(cat run1.txt)"
"$PY" - <<'PYEOF' || fail "report.json of the clean run"
import json
x = json.load(open("out/report.json"))["stages"]["final_tet"]["surface_intersections"]
assert x["pairs"] == 0 and x["surface_faces"] > 0, x
PYEOF

# Resume from a tet_raw.vtu whose two tets overlap, with nothing after it to change the mesh.
"$PY" - <<'PYEOF' || fail "cannot write the overlapping mesh"
import meshio, numpy as np
p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
pts = np.vstack([p, p + 0.2]) + 2.0
cells = [("tetra", np.array([[0, 1, 2, 3], [4, 5, 6, 7]]))]
meshio.write("out/tet_raw.vtu", meshio.Mesh(pts, cells, cell_data={"material": [np.array([1, 1], np.int32)]}))
PYEOF
rm -f out/tet.vtu
"$HEWMESH" -q run labels.nii.gz -o out --from smooth --mesh tet --flow none --improve off > run2.txt 2>&1
rc=$?
[ $rc -ne 0 ] || fail "a run with an overlapping tet mesh succeeded"
grep -q "final tet mesh: [0-9]* pairs of surface faces intersect.*the first near (" run2.txt ||
  fail "the failure does not name the crossing faces: $(cat run2.txt)"
[ "$(grep -c . run2.txt)" -eq 1 ] || fail "more than one line: $(cat run2.txt)"
[ ! -e out/tet.vtu ] || fail "tet.vtu written for an overlapping mesh"
echo "ok: $(cat run2.txt)"
