#!/usr/bin/env bash
# Same input, same output: hewmesh mesh (with --flow gho --improve on), smooth, improve and run give
# byte-identical files over repeated runs and for --threads 1, 2 and 4, on the CPU paths and on lavapipe
# (each compared with itself: GPU results may differ from CPU results within tolerances, not from
# themselves). The label volume is random blobs large enough that the flow's parallel sums split into
# several chunks (tests/engine/flow/test_flow_arrays.cpp checks those sums bit for bit at any thread count).
# Usage: test_determinism.sh HEWMESH SOURCE_DIR WORK_DIR
set -euo pipefail
source "$(dirname "$0")/lib.sh"
needs_python nibabel numpy

"$py" - <<'PY'
import numpy as np, nibabel as nib
from numpy.fft import fftn, ifftn
rng = np.random.default_rng(3)
n = 40
k = np.fft.fftfreq(n)
kx, ky, kz = np.meshgrid(k, k, k, indexing="ij")
g = np.exp(-(kx**2 + ky**2 + kz**2) * (2 * np.pi * 3) ** 2 / 2)
fields = [np.real(ifftn(fftn(rng.normal(size=(n, n, n))) * g)) for _ in range(6)]
lab = np.argmax(np.stack(fields), 0).astype(np.uint16)
lab[:2] = 0; lab[-2:] = 0; lab[:, :2] = 0; lab[:, -2:] = 0; lab[:, :, :2] = 0; lab[:, :, -2:] = 0
nib.save(nib.Nifti1Image(lab, np.eye(4)), "blobs.nii.gz")
# An image for hewmesh run: three nested tissues with noise.
m = 32; z, y, x = np.mgrid[0:m, 0:m, 0:m]
r = np.sqrt((x - 15.5) ** 2 + (y - 15.5) ** 2 + (z - 15.5) ** 2)
img = np.where(r < 7, 150.0, np.where(r < 10, 100.0, np.where(r < 13, 50.0, 0.0)))
img += np.random.default_rng(1).normal(0, 4, img.shape) * (r < 13)
nib.save(nib.Nifti1Image(img.astype(np.float32), np.diag([1.5, 1.5, 1.5, 1.0])), "image.nii.gz")
# For segment: 72^3 voxels (the centroid sums then span several fixed chunks) under a smooth field.
m = 72; z, y, x = np.mgrid[0:m, 0:m, 0:m]
r = np.sqrt((x - 35.5) ** 2 + (y - 35.5) ** 2 + (z - 35.5) ** 2)
img = np.where(r < 15, 150.0, np.where(r < 23, 100.0, np.where(r < 31, 50.0, 0.0))) * (1 + 0.002 * (x - 36))
img += np.random.default_rng(2).normal(0, 8, img.shape) * (r < 31)
nib.save(nib.Nifti1Image(img.astype(np.float32), np.eye(4)), "big.nii.gz")
PY

digest() { md5sum "$@" | awk '{print $1}' | tr '\n' ' '; }
# same NAME N CMD...: runs CMD N times (its outputs go to files named in OUTS), all digests equal.
same() {
  local name=$1 n=$2; shift 2
  local first="" d
  for ((i = 1; i <= n; i++)); do
    local rc=0
    "$@" > "log_${name}_$i.txt" 2>&1 || rc=$?
    ((rc == 0)) || { cat "log_${name}_$i.txt" >&2; fail "$name run $i exited $rc"; }
    d=$(digest $OUTS)
    if [[ -z $first ]]; then first=$d; elif [[ $d != "$first" ]]; then fail "$name: run $i differs ($d vs $first)"; fi
  done
  echo "$first"
}

for dev in cpu gpu; do
  if [[ $dev == gpu ]] && ! has_lavapipe; then continue; fi
  D="--device $dev"
  # The CPU paths get every check; lavapipe (slower here) the combined mesh command and run, repeated.
  runs=5; [[ $dev == gpu ]] && runs=3
  OUTS="m.vtu"
  ref=$(same "mesh_$dev" $runs "$hewmesh" $D mesh blobs.nii.gz -o m.vtu --flow gho --improve on)
  if [[ $dev == cpu ]]; then
    for t in 1 4; do
      [[ $(same "mesh_${dev}_t$t" 1 "$hewmesh" $D --threads $t mesh blobs.nii.gz -o m.vtu --flow gho --improve on) == "$ref" ]] \
        || fail "mesh --flow gho --improve on: --threads $t differs from the default ($dev)"
    done
    "$hewmesh" $D mesh blobs.nii.gz -o raw.vtu > /dev/null 2>&1 || fail "mesh raw.vtu"
    OUTS="s.vtu"
    ref=$(same "smooth_$dev" 3 "$hewmesh" $D smooth raw.vtu -o s.vtu --flow gho)
    [[ $(same "smooth_${dev}_t1" 1 "$hewmesh" $D --threads 1 smooth raw.vtu -o s.vtu --flow gho) == "$ref" ]] \
      || fail "smooth: --threads 1 differs ($dev)"
    OUTS="i.vtu"
    ref=$(same "improve_$dev" 3 "$hewmesh" $D improve s.vtu -o i.vtu)
    [[ $(same "improve_${dev}_t1" 1 "$hewmesh" $D --threads 1 improve s.vtu -o i.vtu) == "$ref" ]] \
      || fail "improve: --threads 1 differs ($dev)"
  fi
  echo "ok: mesh --flow gho --improve on ($runs runs), smooth, improve ($dev)"
  OUTS="out/labels.nii.gz out/tet_raw.vtu out/tet.vtu out/hex.vtu"
  same "run_$dev" 2 "$hewmesh" $D run image.nii.gz -o out --mesh-step 1 --steps 30 > /dev/null
  echo "ok: run, 2 runs ($dev)"
  # The segmentation (every method; HEWCVT with the bias field): repeated and, on the CPU, at 1, 2 and 4
  # threads, which change the speed but not the labels.
  for method in hewcvt ewcvt kmeans; do
    OUTS="seg.nii.gz"
    ref=$(same "segment_${method}_$dev" 2 "$hewmesh" $D segment big.nii.gz -o seg.nii.gz --method $method)
    if [[ $dev == cpu ]]; then
      for t in 1 2 4; do
        [[ $(same "segment_${method}_t$t" 1 "$hewmesh" $D --threads $t segment big.nii.gz -o seg.nii.gz --method $method) == "$ref" ]] \
          || fail "segment --method $method: --threads $t differs from the default ($dev)"
      done
    fi
  done
  echo "ok: segment, every method, repeated$([[ $dev == cpu ]] && echo ' and at 1, 2, 4 threads') ($dev)"
  if [[ $dev == cpu ]]; then
    OUTS="out/labels.nii.gz out/tet_raw.vtu out/tet.vtu out/hex.vtu"
    for t in 1 4; do
      [[ $(same "run_${dev}_t$t" 1 "$hewmesh" $D --threads $t run image.nii.gz -o out --mesh-step 1 --steps 30) == "$(same "run_${dev}_ref" 1 "$hewmesh" $D run image.nii.gz -o out --mesh-step 1 --steps 30)" ]] \
        || fail "run: --threads $t differs from the default ($dev)"
    done
    echo "ok: run at 1 and 4 threads ($dev)"
  fi
done
echo "determinism: ok"
