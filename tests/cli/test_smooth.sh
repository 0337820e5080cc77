#!/bin/bash
# hewmesh smooth on generated meshes of both kinds: a 3-material label volume (a ball inside a slab, a block
# in a corner) meshed with `hewmesh mesh --type hex` and `--type tet`, smoothed with the GHO flow (and the
# hex mesh also with gho-iso, laplace and none). Checks the report's keys, that no element is inverted,
# that every material's volume changes by < 1% under gho, that interface vertices moved (and none did
# under none), that laplace moves more volume than gho, that `check` passes on the outputs and that the
# output keeps the input's elements; the same through `hewmesh mesh --flow/--improve`; bad input exits 2
# with nothing written.
# Usage: test_smooth.sh HEWMESH SOURCE_DIR WORK_DIR
set -u
source "$(dirname "$0")/lib.sh"

"$PY" - <<'PYEOF' || fail "cannot generate inputs"
nx, ny, nz = 18, 16, 14
b = bytearray()
for z in range(nz):
    for y in range(ny):
        for x in range(nx):
            v = 1 if 2 <= z < 10 and 2 <= x < 16 and 2 <= y < 14 else 0
            if (x - 8.5) ** 2 + (y - 7.5) ** 2 + (z - 6.5) ** 2 < 16: v = 2
            if 12 <= x < 16 and 10 <= y < 14 and 6 <= z < 10: v = 3
            b.append(v)
open("labels.raw", "wb").write(b)
PYEOF
RAW="--dims 18,16,14 --raw-type uint8"
"$HEWMESH" -q mesh labels.raw $RAW --type hex -o hex.vtu || fail "mesh --type hex exited $?"
"$HEWMESH" -q mesh labels.raw $RAW --type tet -o tet.vtu || fail "mesh --type tet exited $?"

for kind in hex tet; do
  for flow in gho gho-iso laplace none; do
    [ $kind = tet ] && [ $flow != gho ] && continue
    dev=""  # gho on the default device (lavapipe when present); the comparison flows on the CPU reference
    [ $flow != gho ] && dev="--device cpu"
    "$HEWMESH" -q $dev smooth $kind.vtu -o ${kind}_$flow.vtu --flow $flow --steps 30 --report ${kind}_$flow.json \
      || fail "smooth $kind --flow $flow exited $?"
    [ -s ${kind}_$flow.vtu ] || fail "no ${kind}_$flow.vtu"
    out=$("$HEWMESH" check ${kind}_$flow.vtu) || fail "check on ${kind}_$flow.vtu exited $?: $out"
  done
  "$PY" - $kind <<'PYEOF' || fail "$kind reports"
import json, sys
kind = sys.argv[1]
flows = ["gho", "gho-iso", "laplace", "none"] if kind == "hex" else ["gho"]
rep = {f: json.load(open(f"{kind}_{f}.json")) for f in flows}
for f, r in rep.items():
    for k in ["volume", "rms_displacement", "max_displacement", "steps", "seconds", "kernel_seconds", "inverted",
              "interface_vertices", "max_relative_volume_change"]:
        assert k in r, (f, k)
    assert r["type"] == kind and r["flow"] == f and r["inverted"] == 0, r
    assert sorted(r["volume"]) == ["1", "2", "3"], r["volume"]
    for m, v in r["volume"].items():
        assert v["before"] > 0 and abs(v["after"] - v["before"]) / v["before"] == abs(v["relative_change"]), (f, m, v)
g = rep["gho"]
assert g["steps"] == 30 and g["interface_vertices"] > 0, g
assert g["max_relative_volume_change"] < 0.01, g["volume"]
assert g["rms_displacement"] > 0.01 and g["max_displacement"] >= g["rms_displacement"], g
if kind == "hex":
    # none: no interface vertex moves (the interior relaxation still runs; volumes change by rounding only)
    assert rep["none"]["rms_displacement"] == 0 and rep["none"]["max_relative_volume_change"] < 1e-9, rep["none"]
    assert rep["gho-iso"]["max_relative_volume_change"] < 0.01, rep["gho-iso"]["volume"]
    assert rep["laplace"]["max_relative_volume_change"] > g["max_relative_volume_change"], (rep["laplace"]["volume"], g["volume"])
PYEOF
done

# The outputs keep the input's elements and materials (topology never changes).
"$HEWMESH" quality hex.vtu --json > q0.json && "$HEWMESH" quality hex_gho.vtu --json > q1.json || fail "quality exited $?"
"$PY" -c "
import json
a, b = json.load(open('q0.json')), json.load(open('q1.json'))
assert a['elements'] == b['elements'] and a['vertices'] == b['vertices'], (a['elements'], b['elements'])
" || fail "smoothing changed the hex mesh's elements"

expect_2() {
  local what=$1
  shift
  local err rc
  err=$("$HEWMESH" "$@" 2>&1 >/dev/null)
  rc=$?
  [ $rc -eq 2 ] || fail "$what: exit $rc, expected 2 ($err)"
  [ $(echo "$err" | wc -l) -le 2 ] || fail "$what: more than a short error: $err"
}
# The same flow inside `hewmesh mesh` (--flow, --steps, and --improve for tets): one command gives the
# smoothed (and improved) mesh, its report has the raw quality, the smoothing's and the improvement's
# sections, the written mesh passes check with every material within 1% of its voxel volume.
"$HEWMESH" -q mesh labels.raw $RAW --type tet -o tet_mesh_flow.vtu --flow gho --steps 30 --improve on \
  --report tet_mesh_flow.json || fail "mesh --flow gho --improve on exited $?"
"$HEWMESH" check tet_mesh_flow.vtu > /dev/null || fail "check on mesh --flow --improve output failed"
"$HEWMESH" -q mesh labels.raw $RAW --type hex -o hex_mesh_flow.vtu --flow gho --steps 30 --report hex_mesh_flow.json \
  || fail "mesh --type hex --flow gho exited $?"
"$HEWMESH" check hex_mesh_flow.vtu > /dev/null || fail "check on mesh --type hex --flow output failed"
"$PY" -c "
import json
t = json.load(open('tet_mesh_flow.json'))
for k in ('raw', 'smooth', 'improve'): assert k in t, k
assert t['smooth']['steps'] == 30 and t['smooth']['inverted'] == 0, t['smooth']
assert t['smooth']['rms_displacement'] > 0
assert t['inverted'] == 0 and t['elements'] == t['improve']['after']['elements']
assert t['dihedral_min'] >= t['raw']['dihedral_min'] - 1e-9, (t['dihedral_min'], t['raw']['dihedral_min'])
for m, v in t['materials'].items(): assert abs(v['volume'] - v['voxel_volume']) < 0.01 * v['voxel_volume'], (m, v)
h = json.load(open('hex_mesh_flow.json'))
assert h['smooth']['steps'] == 30 and h['smooth']['inverted'] == 0 and h['inverted'] == 0, h['smooth']
assert h['smooth']['max_relative_volume_change'] < 0.01
# the scaled-Jacobian optimisation after the flow never lowers the worst corner
assert h['smooth']['hex_scaled_jacobian_min_after_optimisation'] >= h['smooth']['hex_scaled_jacobian_min_before_optimisation'] > 0
assert abs(h['scaled_jacobian_min'] - h['smooth']['hex_scaled_jacobian_min_after_optimisation']) < 1e-6
# smoothed while meshing (mesh_hex_smoothed): the issue's hex bounds hold, the interfaces moved and got smoother
assert h['scaled_jacobian_min'] >= 0.3 and h['condition_max'] <= 10, (h['scaled_jacobian_min'], h['condition_max'])
assert h['smooth']['hex_moved_rms'] > 0 and h['smooth']['interface_angle_after'] < h['smooth']['interface_angle_before'], h['smooth']
for m, v in h['materials'].items(): assert abs(v['volume'] - v['voxel_volume']) < 0.02 * v['voxel_volume'], (m, v)
" || fail "mesh --flow/--improve reports"

echo "not a mesh" > junk.vtu
expect_2 "junk input" smooth junk.vtu -o junk_out.vtu
[ -e junk_out.vtu ] && fail "junk input wrote an output"
expect_2 "missing input" smooth nothere.vtu -o missing_out.vtu
expect_2 "negative steps" smooth hex.vtu -o neg.vtu --steps -3
expect_2 "hex --improve" mesh labels.raw $RAW --type hex -o hex_imp.vtu --improve on
[ -e hex_imp.vtu ] && fail "mesh --type hex --improve on wrote an output"
expect_2 "bad --flow in mesh" mesh labels.raw $RAW -o badflow.vtu --flow sideways
[ -e neg.vtu ] && fail "negative steps wrote an output"
echo "ok"
