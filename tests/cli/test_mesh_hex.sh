#!/bin/bash
# hewmesh mesh --type hex / quality / check on generated label volumes: a valid pillowed 3-material hex
# mesh in every format (meshio reads each back with the same hexes and materials), a report carrying the
# issue's keys with no doublet left after pillowing, `check` and `quality` reading the hex files back,
# `check` failing on a hex turned inside out, and clear errors (exit 2, nothing written) for bad input,
# including labels whose boundaries are not manifold when repair is off (the message names the voxel);
# --adaptive (mesh_hex_adaptive, and mesh_hex_octree with --adaptive-scheme octree) checked and reported the same way.
# Usage: test_mesh_hex.sh HEWMESH SOURCE_DIR WORK_DIR
set -u
source "$(dirname "$0")/lib.sh"

"$PY" - <<'PYEOF' || fail "cannot generate inputs"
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
# Two voxels of material 1 meeting along an edge only: not a manifold boundary.
e = bytearray(n)
e[3 + nx * (3 + ny * 3)] = 1
e[4 + nx * (4 + ny * 3)] = 1
open("edge.raw", "wb").write(e)
PYEOF
RAW="--dims 12,10,9 --raw-type uint8"

"$HEWMESH" mesh labels.raw $RAW -o m.vtu --type hex --report r.json || fail "mesh --type hex exited $?"
[ -s m.vtu ] || fail "no m.vtu"
"$PY" - <<'PYEOF' || fail "report keys"
import json
r = json.load(open("r.json"))
for k in ["vertices", "elements", "materials", "scaled_jacobian_min", "scaled_jacobian_mean", "condition_max",
          "inverted", "pillowed_faces", "seconds", "histogram"]:
    assert k in r, k
assert r["type"] == "hex" and r["inverted"] == 0 and r["check"]["ok"], r["check"]
assert r["pillowed_faces"] > 0 and r["doublets_before"] > 0 and r["doublets_after"] == 0, r
assert r["scaled_jacobian_min"] > 0
assert sorted(r["materials"]) == ["1", "2", "3"], r["materials"]
for m, v in r["materials"].items():
    # a 3x3x3 block and an 81-voxel ball: smoothing towards the mass centres shrinks such small blobs
    assert abs(v["volume"] - v["voxel_volume"]) <= 0.1 * v["voxel_volume"], (m, v)
    assert v["elements"] > 0
assert sum(r["histogram"]["scaled_jacobian"]["counts"]) == r["elements"]
PYEOF

out=$("$HEWMESH" check m.vtu) || fail "check on a valid hex mesh exited $?: $out"
echo "$out" | grep -q "ok: .* hexes" || fail "check output: $out"
"$HEWMESH" quality m.vtu --json > q.json || fail "quality exited $?"
"$PY" -c "
import json
q, r = json.load(open('q.json')), json.load(open('r.json'))
assert q['elements'] == r['elements'] and q['vertices'] == r['vertices'], (q['elements'], r['elements'])
assert abs(q['scaled_jacobian_min'] - r['scaled_jacobian_min']) < 1e-9
" || fail "quality --json differs from the mesh report"
"$HEWMESH" quality m.vtu | grep -q "scaled Jacobian min" || fail "quality text output"

for ext in msh mesh inp; do
  "$HEWMESH" -q mesh labels.raw $RAW --type hex -o "m.$ext" || fail "mesh --type hex -o m.$ext exited $?"
  [ -s "m.$ext" ] || fail "no m.$ext"
done
"$HEWMESH" check m.mesh > /dev/null || fail "check m.mesh"
if "$PY" -c "import meshio" 2>/dev/null; then
  "$PY" - <<'PYEOF' || fail "meshio read-back"
import json, meshio, numpy as np
r = json.load(open("r.json"))
for f in ["m.vtu", "m.msh", "m.mesh", "m.inp"]:
    m = meshio.read(f)
    hexes = [c for c in m.cells if c.type == "hexahedron"]
    assert len(hexes) == len(m.cells), (f, [c.type for c in m.cells])
    n = sum(len(c.data) for c in hexes)
    assert n == r["elements"] and len(m.points) == r["vertices"], (f, n, len(m.points))
PYEOF
fi

"$HEWMESH" -q mesh labels.raw $RAW --type hex --pillow off -o nopillow.vtu --report nopillow.json || fail "--pillow off exited $?"
"$PY" -c "
import json
r = json.load(open('nopillow.json'))
assert r['pillowed_faces'] == 0 and r['inverted'] == 0 and r['pillow'] == 'off', r
" || fail "--pillow off report"

# --adaptive-scheme sheets: 3-refinement (cubes of 3 voxels inside at --max-level 1), checked and reported.
"$HEWMESH" -q mesh labels.raw $RAW --type hex --adaptive --adaptive-scheme sheets --max-level 1 -o ad.vtu --report ad.json || fail "--adaptive exited $?"
"$PY" -c "
import json
r = json.load(open('ad.json'))
assert r['check']['ok'] and r['inverted'] == 0 and r['pillowed_faces'] > 0, r['check']
assert r['adaptive']['levels'] == 1 and r['adaptive']['cube_size'] == [3], r['adaptive']
assert r['adaptive']['refined_cubes'][0] > 0 and r['adaptive']['voxel_hexes'] > 0, r['adaptive']
for m, v in r['materials'].items():
    assert abs(v['volume'] - v['voxel_volume']) <= 0.1 * v['voxel_volume'], (m, v)
" || fail "--adaptive report"
"$HEWMESH" check ad.vtu > /dev/null || fail "check on the adaptive hex mesh"

# --adaptive-scheme octree: 2:1 refinement (cubes of 2 voxels inside at --max-level 1), checked and reported.
"$HEWMESH" -q mesh labels.raw $RAW --type hex --adaptive --adaptive-scheme octree --max-level 1 -o oc.vtu --report oc.json || fail "--adaptive-scheme octree exited $?"
"$PY" -c "
import json
r = json.load(open('oc.json'))
assert r['check']['ok'] and r['inverted'] == 0 and r['pillowed_faces'] > 0, r['check']
a = r['adaptive']
assert a['scheme'] == 'octree' and a['levels'] == 1 and a['cube_size'] == [2], a
assert a['refined_cubes'][0] > 0 and a['voxel_hexes'] == a['level_hexes'][0] > 0 and len(a['level_hexes']) == 2, a
assert a['hexes_before_pillow'] == sum(a['level_hexes']) + a['transition_hexes'], a
for m, v in r['materials'].items():
    assert abs(v['volume'] - v['voxel_volume']) <= 0.1 * v['voxel_volume'], (m, v)
" || fail "--adaptive-scheme octree report"
"$HEWMESH" check oc.vtu > /dev/null || fail "check on the octree hex mesh"

# A broken hex mesh: one hex turned inside out (its two quads swapped).
"$PY" - <<'PYEOF' || fail "cannot write broken.mesh"
lines = open("m.mesh").read().split("\n")
i = lines.index("Hexahedra") + 2
v = lines[i].split()
lines[i] = " ".join(v[4:8] + v[0:4] + v[8:])
open("broken.mesh", "w").write("\n".join(lines))
PYEOF
"$HEWMESH" check broken.mesh > broken.txt 2>&1
rc=$?
[ $rc -eq 2 ] || fail "check on a broken hex mesh exited $rc"
grep -qi "non-positive\|non_positive" broken.txt || fail "check did not name the inverted hex: $(cat broken.txt)"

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
expect_error "constant labels" "label 4" mesh const.raw $RAW --type hex -o bad.vtu
expect_error "unknown mesh extension" "expected .vtu" mesh labels.raw $RAW --type hex -o bad.xyz
expect_error "non-manifold labels without repair" "not a manifold at voxel (3, 3, 3)" mesh edge.raw $RAW --type hex --repair off -o bad.vtu
expect_error "hex --adaptive --max-level 5" "at most 4" mesh labels.raw $RAW --type hex --adaptive --adaptive-scheme sheets --max-level 5 -o bad.vtu
expect_error "hex octree --max-level 6" "at most 5" mesh labels.raw $RAW --type hex --adaptive --adaptive-scheme octree --max-level 6 -o bad.vtu
expect_error "--surfaces with hex" "tet only" mesh labels.raw $RAW --type hex --surfaces s.stl -o bad.vtu
expect_error "--step larger than the volume" "only 9 voxels along axis 2" mesh labels.raw $RAW --type hex --step 10 -o bad.vtu

# --step 2: the labels meshed on a grid twice as coarse (cubes of 2 mm), volumes against the input's voxels.
for t in hex tet; do
  "$HEWMESH" mesh labels.raw $RAW --type $t --step 2 -o s2_$t.vtu --report s2_$t.json || fail "mesh --type $t --step 2 exited $?"
done
"$PY" - <<'PYEOF' || fail "--step 2"
import json
import meshio
full = json.load(open("r.json"))
for t in ("hex", "tet"):
    r = json.load(open("s2_%s.json" % t))
    assert r["step"] == 2, r["step"]
    # The input's voxels (1 mm each), not the coarse grid's, whatever the element type.
    for m, s in r["materials"].items():
        assert s["voxels"] == full["materials"][m]["voxels"], (t, m, s, full["materials"][m])
        assert s["voxel_volume"] == s["voxels"], (t, m, s)
    assert abs(r["materials"]["1"]["volume"] - r["materials"]["1"]["voxel_volume"]) < 0.1 * r["materials"]["1"]["voxel_volume"], (t, r["materials"])
m = meshio.read("s2_hex.vtu")
hexes = sum(len(c.data) for c in m.cells if c.type == "hexahedron")
assert 0 < hexes < json.load(open("r.json"))["elements"] / 3, hexes  # a coarser grid: far fewer hexes
ext = m.points.max(axis=0) - m.points.min(axis=0)
assert ext[0] > 9, ext  # still the whole 12 mm block, not a 6-voxel one
PYEOF
echo "PASS"
