#!/bin/bash
# hewmesh mesh / quality / check on generated label volumes: a valid 3-material mesh in every format with
# a report carrying the issue's keys, `check` passing on it and failing on a broken mesh, and clear errors
# (exit 2, nothing written) for constant labels, all background, non-integer and > 65535 labels; the same
# for --adaptive, whose volumes equal the uniform mesh's.
# Usage: test_mesh_tet.sh HEWMESH SOURCE_DIR WORK_DIR
set -u
source "$(dirname "$0")/lib.sh"

"$PY" - <<'PYEOF' || fail "cannot generate inputs"
import struct
nx, ny, nz = 12, 10, 9
b = bytearray()
for z in range(nz):
    for y in range(ny):
        for x in range(nx):
            v = 1 if z < 6 else 0
            if (x - 5) ** 2 + (y - 5) ** 2 + (z - 4) ** 2 < 7: v = 2
            if x >= 9 and y >= 7 and z >= 6: v = 3
            b.append(v)
open("labels.raw", "wb").write(b)
n = nx * ny * nz
open("const.raw", "wb").write(bytes([4]) * n)
open("zero.raw", "wb").write(bytes(n))
open("float.raw", "wb").write(struct.pack("<%df" % n, *([1.5] + [0.0] * (n - 1))))
open("big.raw", "wb").write(struct.pack("<%di" % n, *([70000] + [1] * (n - 1))))
PYEOF
RAW="--dims 12,10,9 --raw-type uint8"

"$HEWMESH" mesh labels.raw $RAW -o m.vtu --type tet --report r.json --surfaces surf.stl || fail "mesh exited $?"
[ -s m.vtu ] || fail "no m.vtu"
for m in 1 2 3; do [ -s "surf_$m.stl" ] || fail "no surf_$m.stl"; done
"$PY" - <<'PYEOF' || fail "report keys"
import json
r = json.load(open("r.json"))
for k in ["vertices", "elements", "materials", "dihedral_min", "dihedral_max", "joe_liu_min", "joe_liu_mean",
          "inverted", "seconds", "histogram"]:
    assert k in r, k
assert r["inverted"] == 0 and r["check"]["ok"]
assert sorted(r["materials"]) == ["1", "2", "3"], r["materials"]
for m, v in r["materials"].items():
    assert abs(v["volume"] - v["voxel_volume"]) <= 0.01 * v["voxel_volume"], (m, v)
    assert v["elements"] > 0
assert sum(r["histogram"]["joe_liu"]["counts"]) == r["elements"]
PYEOF

out=$("$HEWMESH" check m.vtu) || fail "check on a valid mesh exited $?: $out"
echo "$out" | grep -q "ok" || fail "check output: $out"
"$HEWMESH" quality m.vtu --json > q.json || fail "quality exited $?"
"$PY" -c "
import json
q, r = json.load(open('q.json')), json.load(open('r.json'))
assert q['elements'] == r['elements'] and q['vertices'] == r['vertices'], (q['elements'], r['elements'])
assert abs(q['dihedral_min'] - r['dihedral_min']) < 1e-9
" || fail "quality --json differs from the mesh report"
"$HEWMESH" quality m.vtu | grep -q "dihedral angles" || fail "quality text output"

for ext in msh mesh inp; do
  "$HEWMESH" -q mesh labels.raw $RAW -o "m.$ext" || fail "mesh -o m.$ext exited $?"
  [ -s "m.$ext" ] || fail "no m.$ext"
done
"$HEWMESH" check m.mesh > /dev/null || fail "check m.mesh"

# A broken mesh: one tet turned inside out.
"$PY" - <<'PYEOF' || fail "cannot write broken.mesh"
lines = open("m.mesh").read().split("\n")
i = lines.index("Tetrahedra") + 2
a, b, c, d, ref = lines[i].split()
lines[i] = " ".join([a, b, d, c, ref])
open("broken.mesh", "w").write("\n".join(lines))
PYEOF
"$HEWMESH" check broken.mesh > broken.txt 2>&1
rc=$?
[ $rc -eq 2 ] || fail "check on a broken mesh exited $rc"
grep -q "non-positive" broken.txt || fail "check did not name the inverted tet: $(cat broken.txt)"
# An overlapping mesh: two positive tets, the second shifted into the first, so their boundary faces cross.
cat > overlap.mesh <<'MESHEOF'
MeshVersionFormatted 2
Dimension 3
Vertices
8
0 0 0 1
1 0 0 1
0 1 0 1
0 0 1 1
0.2 0.2 0.2 1
1.2 0.2 0.2 1
0.2 1.2 0.2 1
0.2 0.2 1.2 1
Tetrahedra
2
1 2 3 4 1
5 6 7 8 1
End
MESHEOF
"$HEWMESH" check overlap.mesh > overlap.txt 2>&1
rc=$?
[ $rc -eq 2 ] || fail "check on an overlapping mesh exited $rc: $(cat overlap.txt)"
grep -q "surface faces intersect" overlap.txt || fail "check did not report the crossing faces: $(cat overlap.txt)"
"$HEWMESH" check --no-intersections overlap.mesh > /dev/null || fail "check --no-intersections on the overlapping mesh"
"$HEWMESH" check m.vtu | grep -q "no intersecting surface faces" || fail "check does not say the valid mesh's surfaces are embedded"

expect_error() {  # expect_error WHAT PATTERN ARGS...
  local what=$1 pattern=$2
  shift 2
  local err rc
  err=$("$HEWMESH" "$@" 2>&1 >/dev/null)
  rc=$?
  [ $rc -eq 2 ] || fail "$what: exit $rc, expected 2 ($err)"
  echo "$err" | grep -qi -- "$pattern" || fail "$what: message '$err' lacks '$pattern'"
  [ ! -e bad.vtu ] || fail "$what: bad.vtu was written"
}
# Adaptive: the same keys, volumes and interfaces (equal volumes to the uniform mesh's), check passes.
"$HEWMESH" mesh labels.raw $RAW -o a.vtu --type tet --adaptive --max-level 3 --report ra.json || fail "mesh --adaptive exited $?"
"$PY" - <<'PYEOF' || fail "adaptive report"
import json
r, u = json.load(open("ra.json")), json.load(open("r.json"))
for k in ["vertices", "elements", "materials", "dihedral_min", "dihedral_max", "joe_liu_min", "joe_liu_mean",
          "inverted", "seconds", "histogram", "adaptive"]:
    assert k in r, k
assert r["inverted"] == 0 and r["check"]["ok"]
assert r["adaptive"]["max_level"] == 3 and len(r["adaptive"]["cells_per_level"]) >= 1
assert sorted(r["materials"]) == sorted(u["materials"])
for m, v in r["materials"].items():
    for k in ["elements", "volume", "voxels", "voxel_volume"]:
        assert k in v, (m, k)
    assert abs(v["volume"] - u["materials"][m]["volume"]) <= 1e-9 * v["volume"], (m, v, u["materials"][m])
assert sum(r["histogram"]["joe_liu"]["counts"]) == r["elements"]
PYEOF
"$HEWMESH" check a.vtu > /dev/null || fail "check on the adaptive mesh"

expect_error "constant labels" "label 4" mesh const.raw $RAW -o bad.vtu
expect_error "all background" "background" mesh zero.raw $RAW -o bad.vtu
expect_error "non-integer labels" "integer" mesh float.raw --dims 12,10,9 --raw-type float32le -o bad.vtu
expect_error "labels over 65535" "65535" mesh big.raw --dims 12,10,9 --raw-type int32le -o bad.vtu
expect_error "adaptive: constant labels" "label 4" mesh const.raw $RAW -o bad.vtu --adaptive
expect_error "adaptive: all background" "background" mesh zero.raw $RAW -o bad.vtu --adaptive
expect_error "adaptive: non-integer labels" "integer" mesh float.raw --dims 12,10,9 --raw-type float32le -o bad.vtu --adaptive
expect_error "adaptive: labels over 65535" "65535" mesh big.raw --dims 12,10,9 --raw-type int32le -o bad.vtu --adaptive
expect_error "adaptive with moved dual vertices" "mass_centre" mesh labels.raw $RAW -o bad.vtu --adaptive --mass-centre 0.5
expect_error "unknown mesh extension" "expected .vtu" mesh labels.raw $RAW -o bad.xyz
expect_error "missing mesh" "no such file" check missing.vtu
echo "PASS"
