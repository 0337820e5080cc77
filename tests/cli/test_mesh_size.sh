#!/bin/bash
# Per-tissue sizes of the adaptive tet mesh (--size): on nested spheres named by a tissue table, every
# tissue's leaves are no coarser than its size and its tets' edges within √3 × the leaf edge got, the
# volumes are those of the mesh without --size, and the report lists the sizes asked and got; a size
# below one voxel clamps with a note; `hewmesh run --adaptive --size` does the same on the meshing grid;
# --size without --adaptive, with hex meshes, unknown names and bad sizes exit 2 before any work.
# Usage: test_mesh_size.sh HEWMESH SOURCE_DIR WORK_DIR
set -u
source "$(dirname "$0")/lib.sh"
needs_python nibabel

"$PY" - <<'PYEOF' || fail "cannot generate inputs"
import numpy as np, nibabel as nib
n = (40, 34, 44)
sp = (1.0, 1.2, 0.9)
x, y, z = np.meshgrid(*[np.arange(k) for k in n], indexing="ij")
r = np.sqrt(((x - 19.3) * sp[0]) ** 2 + ((y - 16.8) * sp[1]) ** 2 + ((z - 21.6) * sp[2]) ** 2)
lab = np.zeros(n, np.uint8)
for radius, l in [(19, 1), (16.5, 2), (14.5, 3), (12.5, 4), (8, 5)]:
    lab[r < radius] = l
nib.save(nib.Nifti1Image(lab, np.diag(list(sp) + [1.0])), "head.nii.gz")
open("tissues.txt", "w").write("1 scalp\n2 skull\n3 CSF\n4 GM\n5 WM\n")
PYEOF

"$HEWMESH" -q mesh head.nii.gz --tissues tissues.txt -o plain.vtu --adaptive --report plain.json || fail "mesh --adaptive exited $?"
"$HEWMESH" mesh head.nii.gz --tissues tissues.txt -o sized.vtu --adaptive --size "GM=1.3,WM=2.4,scalp=5,default=2.5" \
  --report sized.json 2> sized.err || fail "mesh --adaptive --size exited $?"
grep -q "below one voxel" sized.err && fail "a note for a size above one voxel: $(cat sized.err)"
"$HEWMESH" check sized.vtu > /dev/null || fail "check on the sized mesh"
"$PY" - <<'PYEOF' || fail "sized report"
import json, math
p, s = json.load(open("plain.json")), json.load(open("sized.json"))
assert s["check"]["ok"] and s["inverted"] == 0
assert s["adaptive"]["size"] == "GM=1.3,WM=2.4,scalp=5,default=2.5"
sizes = {t["name"]: t for t in s["adaptive"]["sizes"]}
plain = {t["name"]: t for t in p["adaptive"]["sizes"]}
want = {"scalp": (5, 2), "skull": (2.5, 1), "CSF": (2.5, 1), "GM": (1.3, 0), "WM": (2.4, 1)}  # h = 1.2 mm (float32)
diag = math.sqrt(1.0 ** 2 + 1.2 ** 2 + 0.9 ** 2)
for name, (asked, cap) in want.items():
    t = sizes[name]
    assert t["size_asked_mm"] == asked and t["level_cap"] == cap, t
    assert abs(t["leaf_edge_mm"] - 1.2 * 2 ** cap) < 1e-6 and t["leaf_edge_mm"] <= asked * (1 + 1e-6) and not t["clamped"], t
    assert 0 <= t["coarsest_level"] <= cap, t
    assert t["max_edge_mm"] <= diag * 2 ** cap * (1 + 1e-6) and t["max_edge_mm"] <= math.sqrt(3) * asked * (1 + 1e-6), t
    assert plain[name]["size_asked_mm"] is None and plain[name]["level_cap"] == 5, plain[name]
assert sizes["GM"]["tets"] > plain["GM"]["tets"], (sizes["GM"], plain["GM"])
assert sizes["GM"]["mean_edge_mm"] < plain["GM"]["mean_edge_mm"]
for m, v in s["materials"].items():
    assert abs(v["volume"] - p["materials"][m]["volume"]) <= 1e-9 * v["volume"], (m, v, p["materials"][m])
PYEOF

# Below one voxel: clamped to one voxel, with a note.
"$HEWMESH" mesh head.nii.gz --tissues tissues.txt -o small.vtu --adaptive --size gm=0.4 --report small.json 2> small.err ||
  fail "mesh --size gm=0.4 exited $?"
grep -q "GM=0.4 mm is below one voxel" small.err || fail "no clamp note: $(cat small.err)"
"$PY" -c "
import json
t = {t['name']: t for t in json.load(open('small.json'))['adaptive']['sizes']}['GM']
assert t['clamped'] and t['level_cap'] == 0 and t['coarsest_level'] == 0, t
" || fail "clamped size in the report"

# hewmesh run: the same sizes on the meshing grid, listed in report.json.
"$HEWMESH" -q run --labels head.nii.gz --tissues tissues.txt --mesh tet --mesh-step 1 --flow none --improve off --adaptive \
  --size "GM=1.3,WM=3" -o run || fail "run --adaptive --size exited $?"
"$PY" - <<'PYEOF' || fail "run report"
import json
r = json.load(open("run/report.json"))
assert r["parameters"]["tet_sizes"] == "GM=1.3,WM=3"
sizes = {t["name"]: t for t in r["stages"]["mesh_tet"]["adaptive"]["sizes"]}
assert sizes["GM"]["level_cap"] == 0 and sizes["WM"]["level_cap"] == 1 and sizes["CSF"]["size_asked_mm"] is None, sizes
PYEOF

# Refused before any work (a missing input shows that nothing was read), exit 2, nothing written.
expect_error() {
  local what=$1 pattern=$2
  shift 2
  local err rc
  err=$("$HEWMESH" "$@" 2>&1 >/dev/null)
  rc=$?
  [ $rc -eq 2 ] || fail "$what: exit $rc, expected 2 ($err)"
  echo "$err" | grep -qi -- "$pattern" || fail "$what: message '$err' lacks '$pattern'"
  [ ! -e bad.vtu ] && [ ! -e bad ] || fail "$what: output was written"
}
expect_error "mesh --size without --adaptive" "requires --adaptive" mesh missing.nii.gz -o bad.vtu --size GM=1
expect_error "run --size without --adaptive" "requires --adaptive" run missing.nii.gz -o bad --size GM=1
expect_error "mesh --size with hex" "adaptive tet mesh" mesh missing.nii.gz -o bad.vtu --type hex --adaptive --size 4=1
expect_error "run --size with hex only" "adaptive tet mesh" run --labels head.nii.gz --mesh hex --adaptive --size 4=1 -o bad
expect_error "unknown tissue" "unknown tissue 'brain'" mesh missing.nii.gz --tissues tissues.txt -o bad.vtu --adaptive --size GM=1,brain=2
expect_error "names without a table" "unknown tissue 'GM'" mesh missing.nii.gz -o bad.vtu --adaptive --size GM=1
expect_error "negative size" "got '-1'" mesh missing.nii.gz -o bad.vtu --adaptive --size 4=-1
expect_error "not a number" "got 'nan'" mesh missing.nii.gz -o bad.vtu --adaptive --size 4=nan
expect_error "no size" "expected NAME=MM, got 'GM'" mesh missing.nii.gz --tissues tissues.txt -o bad.vtu --adaptive --size GM
expect_error "run: unknown tissue" "unknown tissue 'gray'" run --labels head.nii.gz --tissues tissues.txt --adaptive --size gray=1 -o bad
echo "ok"
