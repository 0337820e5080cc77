#!/usr/bin/env bash
set -uo pipefail
# Ctrl-C inside the improvement stage of hewmesh run: SIGINT once the "[improve] started" line appears;
# the run stops within a second with exit 130, says so in one line, and leaves no temporary file in the
# output folder (the stages already finished keep their files, complete).
source "$(dirname "$0")/lib.sh"
needs_python numpy nibabel

# Three nested noisy tissues, 48^3 voxels (about half a million tets), smoothed by 20 flow steps: the
# improver works on it for several seconds (the voxel mesh alone it improves in under one).
"$py" - <<'PY'
import numpy as np, nibabel as nib
n = 48; z, y, x = np.mgrid[0:n, 0:n, 0:n]
r = np.sqrt((x - 23.5) ** 2 + (y - 23.5) ** 2 + (z - 23.5) ** 2)
r += 2.5 * np.sin(x / 4.0) * np.cos(y / 5.0)
img = np.where(r < 9, 150.0, np.where(r < 15, 100.0, np.where(r < 21, 50.0, 0.0)))
img += np.random.default_rng(3).normal(0, 6, img.shape) * (r < 21)
nib.save(nib.Nifti1Image(img.astype(np.float32).transpose(2, 1, 0), np.eye(4)), "blobs.nii.gz")
PY

interrupt_in_improve() {  # $1: device
  rm -rf out run.log
  "$hewmesh" --device "$1" run blobs.nii.gz -o out --mesh tet --mesh-step 1 --flow gho --steps 20 2> run.log &
  local pid=$! t0 t1 rc=0
  for _ in $(seq 1 1200); do  # up to 120 s to reach the stage
    grep -q '^\[improve\] started' run.log && break
    kill -0 $pid 2> /dev/null || { cat run.log; echo "run ended before the improve stage"; exit 1; }
    sleep 0.1
  done
  grep -q '^\[improve\] started' run.log || { kill -9 $pid; cat run.log; echo "improve stage not reached"; exit 1; }
  for _ in $(seq 1 200); do  # tet_raw.vtu, written beside the flow, renamed into place once complete
    [[ -e out/tet_raw.vtu ]] && break
    sleep 0.05
  done
  sleep 0.3  # inside the stage
  t0=$(date +%s.%N)
  kill -INT $pid
  wait $pid || rc=$?
  t1=$(date +%s.%N)
  local took
  took=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.2f", b - a }')
  echo "device $1: exit $rc, $took s after SIGINT"
  [[ $rc == 130 ]] || { cat run.log; echo "expected exit 130 after SIGINT, got $rc"; exit 1; }
  grep -q '^\[improve\] done' run.log && { cat run.log; echo "the improve stage finished although interrupted"; exit 1; }
  awk -v t="$took" 'BEGIN { exit !(t < 1.0) }' || { cat run.log; echo "took $took s to stop (expected under 1 s)"; exit 1; }
  grep -qi 'interrupted' run.log || { cat run.log; echo "no 'interrupted' message"; exit 1; }
  local left
  left=$(find out -name '*.tmp*' -o -name '.*' -type f | head -5)
  [[ -z $left ]] || { echo "temporary files left: $left"; exit 1; }
  [[ ! -e out/tet.vtu ]] || { echo "tet.vtu written by an interrupted run"; exit 1; }
  [[ -s out/labels.nii.gz ]] || { ls -la out; echo "the finished segment stage lost labels.nii.gz"; exit 1; }
  [[ -s out/tet_raw.vtu ]] || { ls -la out; echo "the finished mesh stage lost tet_raw.vtu"; exit 1; }
  "$hewmesh" -q check --no-intersections out/tet_raw.vtu || { echo "tet_raw.vtu is not a complete mesh"; exit 1; }
  "$py" -c 'import nibabel as nib, sys; nib.load("out/labels.nii.gz").get_fdata()' || { echo "labels.nii.gz unreadable"; exit 1; }
}

interrupt_in_improve cpu
if has_lavapipe; then interrupt_in_improve gpu; fi
echo "OK"
