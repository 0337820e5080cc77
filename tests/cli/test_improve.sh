#!/bin/bash
# hewmesh improve on a generated 3-material mesh, raw and GHO-smoothed: the output is valid, its worst
# quality is no lower than the input's, its interfaces keep their faces within the gate, material volumes
# within 1%, and the report carries the issue's keys (before/after quality with histograms, operations per
# pass, interface Hausdorff, seconds); the output file is read back by `hewmesh quality`. Bad input (a
# missing file, an inverted tet, an unknown extension) exits 2 with nothing written.
# Usage: test_improve.sh HEWMESH SOURCE_DIR WORK_DIR
set -u
source "$(dirname "$0")/lib.sh"

"$PY" - <<'PYEOF' || fail "cannot generate labels"
nx, ny, nz = 14, 13, 12
b = bytearray()
for z in range(nz):
    for y in range(ny):
        for x in range(nx):
            v = 1 if z < 7 else 0
            if (x - 6) ** 2 + (y - 6) ** 2 + (z - 5) ** 2 < 12: v = 2
            if x >= 10 and y >= 8 and z >= 6: v = 3
            b.append(v)
open("labels.raw", "wb").write(b)
PYEOF
"$HEWMESH" -q mesh labels.raw --dims 14,13,12 --raw-type uint8 -o raw.vtu || fail "mesh exited $?"
"$HEWMESH" -q --device cpu smooth raw.vtu -o smooth.vtu --steps 20 || fail "smooth exited $?"

for in in raw smooth; do
  "$HEWMESH" improve $in.vtu -o ${in}_imp.vtu --max-passes 6 --report ${in}_r.json > ${in}_out.txt 2>&1 ||
    fail "improve $in exited $?: $(cat ${in}_out.txt)"
  [ -s ${in}_imp.vtu ] || fail "no ${in}_imp.vtu"
  "$HEWMESH" check ${in}_imp.vtu > /dev/null || fail "check ${in}_imp.vtu"
  "$HEWMESH" quality ${in}_imp.vtu --json > ${in}_q.json || fail "quality ${in}_imp.vtu"
  "$PY" - "$in" <<'PYEOF' || fail "report of $in"
import json, sys
name = sys.argv[1]
r = json.load(open(name + "_r.json"))
q = json.load(open(name + "_q.json"))
for k in ["before", "after", "operations", "passes", "interface_hausdorff_before", "interface_hausdorff_after",
          "max_relative_volume_change", "seconds", "stop_reason"]:
    assert k in r, k
b, a = r["before"], r["after"]
for s in (b, a):
    for k in ["dihedral_min", "dihedral_max", "joe_liu_min", "joe_liu_mean", "histogram", "inverted"]:
        assert k in s, k
    assert sum(s["histogram"]["joe_liu"]["counts"]) == s["elements"]
assert a["inverted"] == 0
assert a["joe_liu_min"] >= b["joe_liu_min"] - 1e-12, (b["joe_liu_min"], a["joe_liu_min"])
assert a["dihedral_min"] >= b["dihedral_min"] - 1e-9 or a["joe_liu_min"] > b["joe_liu_min"]
assert r["interface_hausdorff_before"] == 0
assert 0 <= r["interface_hausdorff_after"] <= r["interface_gate"] + 1e-9, r["interface_hausdorff_after"]
assert r["max_relative_volume_change"] < 0.01
assert len(r["passes"]) >= 1
p = r["passes"][0]
for op in ["flip_23", "flip_32", "flip_44", "edge_removal_5plus", "edge_split", "smoothing"]:
    assert p["operations"][op]["attempts"] >= p["operations"][op]["successes"] >= 0, op
tot = r["operations"]
assert sum(tot[op]["successes"] for op in tot) > 0, "nothing was improved"
assert abs(q["joe_liu_min"] - a["joe_liu_min"]) < 1e-6, (q["joe_liu_min"], a["joe_liu_min"])
assert q["elements"] == a["elements"]
PYEOF
done

# --volume-budget bounds the per-material volume drift the report measures.
"$HEWMESH" improve smooth.vtu -o budget_imp.vtu --max-passes 4 --volume-budget 0.0005 --report budget_r.json > budget_out.txt 2>&1 ||
  fail "improve --volume-budget exited $?: $(cat budget_out.txt)"
"$PY" -c 'import json; r = json.load(open("budget_r.json")); assert r["max_relative_volume_change"] <= 0.0005 + 1e-9, r["max_relative_volume_change"]' ||
  fail "volume change above --volume-budget 0.0005"
"$HEWMESH" improve smooth.vtu -o x.vtu --volume-budget 0.5 > /dev/null 2>&1 && fail "--volume-budget 0.5 accepted"

# The inverted-tet input: one tet of the Medit file turned inside out.
"$HEWMESH" -q mesh labels.raw --dims 14,13,12 --raw-type uint8 -o m.mesh || fail "mesh -o m.mesh"
"$PY" - <<'PYEOF' || fail "cannot write broken.mesh"
lines = open("m.mesh").read().split("\n")
i = lines.index("Tetrahedra") + 2
a, b, c, d, ref = lines[i].split()
lines[i] = " ".join([a, b, d, c, ref])
open("broken.mesh", "w").write("\n".join(lines))
PYEOF

expect_error() {  # expect_error WHAT PATTERN ARGS...
  local what=$1 pattern=$2
  shift 2
  local err rc
  err=$("$HEWMESH" "$@" 2>&1 >/dev/null)
  rc=$?
  [ $rc -eq 2 ] || fail "$what: exit $rc, expected 2 ($err)"
  echo "$err" | grep -qi -- "$pattern" || fail "$what: message '$err' lacks '$pattern'"
  [ ! -e bad.vtu ] || fail "$what: bad.vtu was written"
  [ ! -e bad.json ] || fail "$what: bad.json was written"
}
expect_error "missing mesh" "no such file" improve missing.vtu -o bad.vtu --report bad.json
expect_error "inverted input" "broken.mesh" improve broken.mesh -o bad.vtu --report bad.json
expect_error "unknown extension" "expected .vtu" improve raw.vtu -o bad.xyz
expect_error "bad cleanup targets" "cleanup-targets" improve raw.vtu -o bad.vtu --cleanup-targets 0.3,30,20 --report bad.json
echo "PASS"
