#!/usr/bin/env bash
# hewmesh mesh --memory-limit: a uniform tet or hex mesh estimated past the limit (mesh/tet_mesh_size.h,
# mesh/hex_mesh_size.h), or an adaptive tet mesh whose octree alone is past it, is refused before it is made, exit 2, one line naming the estimate and a --step
# that fits, and a file already at the output path is left as it was; under the limit the mesh is made;
# a bad size is refused.
# Usage: test_mesh_memory.sh HEWMESH SOURCE_DIR WORK_DIR
set -euo pipefail
source "$(dirname "$0")/lib.sh"
needs_python nibabel numpy

"$py" - <<'PY'
import numpy as np, nibabel as nib
n = 40; z, y, x = np.mgrid[0:n, 0:n, 0:n]
r = np.sqrt((x - 19.5) ** 2 + (y - 19.5) ** 2 + (z - 19.5) ** 2)
lab = np.where(r < 8, 2, np.where(r < 16, 1, 0)).astype(np.uint16)
nib.save(nib.Nifti1Image(lab, np.eye(4)), "spheres.nii.gz")
PY

echo "kept" > out.vtu
rc=0
"$hewmesh" mesh spheres.nii.gz -o out.vtu --memory-limit 1M 2> err.txt > /dev/null || rc=$?
((rc == 2)) || fail "mesh past --memory-limit 1M: exit $rc, expected 2 ($(cat err.txt))"
(($(wc -l < err.txt) == 1)) || fail "expected one line of error, got: $(cat err.txt)"
grep -q "would have about [0-9]* k tets" err.txt || fail "no estimate in: $(cat err.txt)"
grep -q "MB at 80 bytes per tet" err.txt || fail "no bytes per tet in: $(cat err.txt)"
grep -q "that --memory-limit allows; mesh with --step [0-9]* or more$" err.txt || fail "no remedy in: $(cat err.txt)"
[[ $(cat out.vtu) == kept ]] || fail "the refused run touched out.vtu"
echo "ok: refused before meshing: $(cat err.txt)"
# --adaptive is named as a way out only where its octree (3.4 MB here) fits the limit.
rc=0
"$hewmesh" mesh spheres.nii.gz -o out.vtu --memory-limit 10M 2> err.txt > /dev/null || rc=$?
((rc == 2)) && grep -q "mesh with --step [0-9]* or more, or --adaptive" err.txt || fail "10M: exit $rc, $(cat err.txt)"

rc=0
"$hewmesh" mesh spheres.nii.gz -o out.vtu --memory-limit 1M --improve on 2> err.txt > /dev/null || rc=$?
((rc == 2)) && grep -q "300 bytes per tet with the flow or the improvement" err.txt \
  || fail "--improve on: exit $rc, $(cat err.txt)"

# The step it names fits the same limit.
step=$(sed -n 's/.*mesh with --step \([0-9]*\) or more.*/\1/p' err.txt)
"$hewmesh" -q mesh spheres.nii.gz -o out.vtu --memory-limit 1M --improve on --step "$step" 2> err.txt \
  || fail "--step $step (the step the refusal named) was refused too: $(cat err.txt)"

# Hexes: 420 bytes each (540 with the flow); the spheres' ~25 k voxels and pillows are about 10 MB.
echo "kept" > out.vtu
rc=0
"$hewmesh" mesh spheres.nii.gz --type hex -o out.vtu --memory-limit 4M 2> err.txt > /dev/null || rc=$?
((rc == 2)) && (($(wc -l < err.txt) == 1)) || fail "hex past --memory-limit 4M: exit $rc, $(cat err.txt)"
grep -q "the hex mesh at --step 1 would have about [0-9]* k hexes, [0-9]* MB at 420 bytes per hex, more than" err.txt \
  || fail "hex: no estimate in: $(cat err.txt)"
[[ $(cat out.vtu) == kept ]] || fail "the refused hex run touched out.vtu"
rc=0
"$hewmesh" mesh spheres.nii.gz --type hex -o out.vtu --memory-limit 4M --flow gho 2> err.txt > /dev/null || rc=$?
((rc == 2)) && grep -q "540 bytes per hex with the flow" err.txt || fail "hex --flow gho: exit $rc, $(cat err.txt)"
step=$(sed -n 's/.*mesh with --step \([0-9]*\) or more.*/\1/p' err.txt)
"$hewmesh" -q mesh spheres.nii.gz --type hex -o hex.vtu --memory-limit 4M --flow gho --step "$step" 2> err.txt \
  || fail "hex --step $step (the step the refusal named) was refused too: $(cat err.txt)"
"$py" -c "import meshio, sys; m = meshio.read('hex.vtu'); sys.exit(0 if len(m.cells_dict['hexahedron']) > 100 else 1)" \
  || fail "hex.vtu is not a hex mesh"
echo "ok: hex meshes refused and made by the same rule"

# Adaptive tets: the octree alone costs 48 bytes per voxel of the padded grid (42³: 3.4 MB).
echo "kept" > out.vtu
rc=0
"$hewmesh" mesh spheres.nii.gz --adaptive -o out.vtu --memory-limit 2M 2> err.txt > /dev/null || rc=$?
((rc == 2)) && (($(wc -l < err.txt) == 1)) || fail "adaptive past --memory-limit 2M: exit $rc, $(cat err.txt)"
grep -q "the adaptive tet mesh at --step 1 needs about 3 MB for its octree of 0.07 M voxels (48 bytes per voxel)" err.txt \
  || fail "adaptive: no estimate in: $(cat err.txt)"
[[ $(cat out.vtu) == kept ]] || fail "the refused adaptive run touched out.vtu"
step=$(sed -n 's/.*mesh with --step \([0-9]*\) or more.*/\1/p' err.txt)
"$hewmesh" -q mesh spheres.nii.gz --adaptive -o out.vtu --memory-limit 2M --step "$step" 2> err.txt \
  || fail "adaptive --step $step (the step the refusal named) was refused too: $(cat err.txt)"
echo "ok: adaptive tet meshes refused by their octree's size"

"$hewmesh" -q mesh spheres.nii.gz -o out.vtu --memory-limit 1G || fail "mesh under --memory-limit 1G failed"
"$py" -c "import meshio, sys; m = meshio.read('out.vtu'); sys.exit(0 if len(m.cells_dict['tetra']) > 1000 else 1)" \
  || fail "out.vtu is not a tet mesh"
echo "ok: meshed under the limit"

for bad in 12X 0 -5G G 1.5Q; do
  rc=0
  "$hewmesh" mesh spheres.nii.gz -o bad.vtu --memory-limit "$bad" 2> err.txt > /dev/null || rc=$?
  ((rc == 2)) && grep -q -- "--memory-limit" err.txt || fail "--memory-limit $bad: exit $rc, $(cat err.txt)"
  [[ ! -e bad.vtu ]] || fail "--memory-limit $bad wrote bad.vtu"
done
echo "ok: bad sizes refused"
