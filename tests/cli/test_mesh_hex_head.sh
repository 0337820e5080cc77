#!/bin/bash
# hewmesh mesh --type hex --head on ragged head labels (nested spheres WM, GM, CSF, skull, scalp with
# one-voxel CSF and skull, a share of the voxels copying a neighbour's label): the head's rules are
# enforced on the meshing grid and kept by the hex repair, so check --forbid head finds no contact, at
# step 1 and step 2; without --head the same labels give a mesh with forbidden contacts (exit 2).
set -u
source "$(dirname "$0")/lib.sh"
needs_python numpy nibabel
"$PY" - <<'PY' || fail "python could not write the test labels"
import numpy as np, nibabel as nib
n = 40
i, j, k = np.meshgrid(np.arange(n), np.arange(n), np.arange(n), indexing="ij")
r = np.sqrt((i - 19.6) ** 2 + (j - 20.2) ** 2 + (k - 19.9) ** 2)
l = np.zeros(r.shape, np.uint8)
for lab, rad in ((1, 18.5), (2, 15.5), (3, 14.5), (4, 13.5), (5, 8.0)): l[r < rad] = lab
rng = np.random.default_rng(26)
pick = rng.random(l.shape) < 0.3
axis, sign = rng.integers(0, 3, l.shape), rng.choice([-1, 1], l.shape)
out = l.copy()
for a in range(3):
    for s in (-1, 1):
        m = pick & (axis == a) & (sign == s)
        out[m] = np.roll(l, -s, axis=a)[m]
nib.save(nib.Nifti1Image(out, np.eye(4)), "ragged.nii.gz")
PY
for step in 1 2; do
  "$BIN" mesh --type hex --head --step $step ragged.nii.gz -o head$step.vtu > mesh$step.log 2>&1 || { cat mesh$step.log; fail "mesh --type hex --head --step $step exited $?"; }
  "$BIN" check head$step.vtu --forbid head --no-intersections > check$step.log 2>&1 || { cat check$step.log; fail "step $step: forbidden contacts in the hex mesh of --head"; }
  grep -q "no forbidden contact" check$step.log || { cat check$step.log; fail "step $step: check did not report the contacts"; }
done
"$BIN" mesh --type hex ragged.nii.gz -o plain.vtu > plain.log 2>&1 || { cat plain.log; fail "mesh --type hex exited $?"; }
"$BIN" check plain.vtu --forbid head --no-intersections > plaincheck.log 2>&1
rc=$?
[ $rc -eq 2 ] || { cat plaincheck.log; fail "without --head the ragged labels should give forbidden contacts (exit 2), got $rc"; }
echo "PASS"
