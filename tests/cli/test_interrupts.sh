#!/usr/bin/env bash
set -uo pipefail
# Ctrl-C (SIGINT) and SIGTERM in every long command: each is started on an input that keeps it busy for
# several seconds, signalled once it has run ~1.5 s, and must end with exit 130 within 1 s of the signal,
# say "interrupted", leave no temporary (.hewmesh-tmp-*) behind, and leave the file that was at its
# output path before byte for byte as it was.
source "$(dirname "$0")/lib.sh"
needs_python numpy nibabel

"$py" - <<'PY'
import numpy as np, nibabel as nib
# Three nested noisy tissues: an image to segment and its labels to mesh (64^3), a bigger image to convert.
n = 64; z, y, x = np.mgrid[0:n, 0:n, 0:n]
r = np.sqrt((x - 31.5) ** 2 + (y - 31.5) ** 2 + (z - 31.5) ** 2) + 2.5 * np.sin(x / 4.0) * np.cos(y / 5.0)
img = np.where(r < 12, 150.0, np.where(r < 20, 100.0, np.where(r < 28, 50.0, 0.0)))
img += np.random.default_rng(3).normal(0, 6, img.shape) * (r < 28)
nib.save(nib.Nifti1Image(img.astype(np.float32).transpose(2, 1, 0), np.eye(4)), "blobs.nii.gz")
lab = np.where(r < 12, 3, np.where(r < 20, 2, np.where(r < 28, 1, 0))).astype(np.uint16)
nib.save(nib.Nifti1Image(lab.transpose(2, 1, 0), np.eye(4)), "labels.nii.gz")
# Labels for a mesh big enough that reading and measuring it takes seconds (120^3; at 80^3 check and
# quality finished within the 1.5 s once large blocks got huge pages).
n = 120; z, y, x = np.mgrid[0:n, 0:n, 0:n]
r = np.sqrt((x - 59.5) ** 2 + (y - 59.5) ** 2 + (z - 59.5) ** 2) + 3.6 * np.sin(x / 6.0) * np.cos(y / 7.0)
big_lab = np.where(r < 23, 3, np.where(r < 37, 2, np.where(r < 53, 1, 0))).astype(np.uint16)
nib.save(nib.Nifti1Image(big_lab, np.eye(4)), "big_labels.nii.gz")
# Noise that the segmentation needs many iterations for (160^3: 26 iterations, 5 s; at 96^3 its 43
# iterations ended within the 1.5 s on a quiet machine), and big volumes to convert and evaluate (the
# labels at 480^3: at 320^3 evaluate finished within the 1.5 s once large blocks got huge pages).
rng = np.random.default_rng(1)
nib.save(nib.Nifti1Image(rng.normal(100, 40, (160, 160, 160)).astype(np.float32), np.eye(4)), "noise.nii.gz")
nib.save(nib.Nifti1Image(rng.normal(100, 30, (320, 320, 320)).astype(np.float32), np.eye(4)), "big.nii")
nib.save(nib.Nifti1Image(rng.integers(0, 4, (480, 480, 480)).astype(np.uint16), np.eye(4)), "big_labels.nii")
PY
"$hewmesh" -q mesh labels.nii.gz -o mesh.vtu --step 2 || fail "could not make the test mesh"
"$hewmesh" -q mesh labels.nii.gz -o full.vtu || fail "could not make the full-resolution test mesh"
"$hewmesh" -q mesh big_labels.nii.gz -o big.vtu || fail "could not make the big test mesh"
"$hewmesh" -q mesh labels.nii.gz -o hex.vtu --type hex --step 2 || fail "could not make the test hex mesh"

failures=0
bad() { echo "FAIL [$case_name]: $*"; failures=$((failures + 1)); }

# interrupt NAME SIGNAL OUTPUT -- COMMAND...: OUTPUT (or -) is the file the command would write; it holds
# "previous" before the run and must still hold it after.
interrupt() {
  case_name=$1; local sig=$2 out=$3; shift 4
  rm -rf case && mkdir case
  [[ $out != - ]] && echo previous > "case/$out"
  (cd case && exec "$hewmesh" "$@" 2> ../err.log > /dev/null) &
  local pid=$! t0 t1 rc=0 took
  sleep 1.5
  if ! kill -0 $pid 2> /dev/null; then
    wait $pid; bad "ended (exit $?) before the signal: the input is too small"; cat err.log; return
  fi
  t0=$(date +%s.%N)
  kill -"$sig" $pid
  wait $pid || rc=$?
  t1=$(date +%s.%N)
  took=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.2f", b - a }')
  local how="at a safe point"
  grep -q 'between safe points' err.log && how="by the deadline"
  echo "$case_name: SIG$sig -> exit $rc after $took s ($how)"
  [[ $rc == 130 ]] || { bad "exit $rc, expected 130"; cat err.log; }
  awk -v t="$took" 'BEGIN { exit !(t < 1.0) }' || bad "took $took s to stop (expected under 1 s)"
  grep -qi interrupted err.log || { bad "no 'interrupted' message"; cat err.log; }
  local left; left=$(find case -name '*hewmesh-tmp*' | head -3)
  [[ -z $left ]] || bad "temporaries left: $left"
  if [[ $out != - ]]; then
    [[ $(cat "case/$out" 2> /dev/null) == previous ]] || bad "the previous $out was replaced or lost"
  fi
}

W=$work
interrupt segment INT seg.nii.gz -- segment "$W/noise.nii.gz" -o seg.nii.gz --classes 8 --max-iter 100000 --report r.json
interrupt segment-term TERM seg.nii.gz -- segment "$W/noise.nii.gz" -o seg.nii.gz --classes 8 --max-iter 100000
interrupt stability INT - -- stability "$W/noise.nii.gz" --classes 8 --runs 1000
interrupt mesh-flow-improve INT m.vtu -- mesh "$W/labels.nii.gz" -o m.vtu --step 2 --flow gho --steps 100000 --improve on --report m.json
interrupt mesh-hex INT h.vtu -- mesh "$W/labels.nii.gz" -o h.vtu --type hex --flow gho --steps 100000
interrupt smooth INT s.vtu -- smooth "$W/mesh.vtu" -o s.vtu --flow gho --steps 100000 --report s.json
interrupt smooth-hex-term TERM s.vtu -- smooth "$W/hex.vtu" -o s.vtu --flow gho --steps 100000
interrupt improve INT i.vtu -- improve "$W/full.vtu" -o i.vtu --max-passes 1000 --cleanup-rounds 100 --report i.json
interrupt convert INT c.nii.gz -- convert "$W/big.nii" c.nii.gz
interrupt convert-term TERM c.nrrd -- convert "$W/big.nii" c.nrrd
interrupt convert-zarr INT - -- convert "$W/big.nii" c.zarr --chunks 32,32,32 --compressor gzip
interrupt evaluate INT - -- evaluate "$W/big_labels.nii" --truth "$W/big_labels.nii" --json
interrupt check INT - -- check "$W/big.vtu"
interrupt quality INT - -- quality "$W/big.vtu" --json
interrupt run-segment INT - -- run "$W/noise.nii.gz" -o out --classes 8 --max-iter 100000 --mesh tet

[[ $failures == 0 ]] || { echo "$failures case(s) failed"; exit 1; }
echo OK
