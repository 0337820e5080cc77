#!/usr/bin/env bash
# Same input, same output on the CPU paths: hewmesh mesh (with --flow gho --improve on), smooth, improve,
# run and segment (every method) give byte-identical files over repeated runs and for --threads 1, 2 and 4.
# The lavapipe half is test_determinism_gpu.sh (a test of its own, so ctest runs the two side by side).
# Usage: test_determinism.sh HEWMESH SOURCE_DIR WORK_DIR
set -euo pipefail
source "$(dirname "$0")/lib.sh"
source "$(dirname "$0")/determinism_lib.sh"

D="--device cpu"
runs=3
OUTS="m.vtu"
ref=$(same mesh_cpu $runs "$hewmesh" $D mesh blobs.nii.gz -o m.vtu --flow gho --improve on)
for t in 1 4; do
  [[ $(same "mesh_cpu_t$t" 1 "$hewmesh" $D --threads $t mesh blobs.nii.gz -o m.vtu --flow gho --improve on) == "$ref" ]] \
    || fail "mesh --flow gho --improve on: --threads $t differs from the default"
done
"$hewmesh" $D mesh blobs.nii.gz -o raw.vtu > /dev/null 2>&1 || fail "mesh raw.vtu"
OUTS="s.vtu"
ref=$(same smooth_cpu $runs "$hewmesh" $D smooth raw.vtu -o s.vtu --flow gho)
[[ $(same smooth_cpu_t1 1 "$hewmesh" $D --threads 1 smooth raw.vtu -o s.vtu --flow gho) == "$ref" ]] \
  || fail "smooth: --threads 1 differs"
OUTS="i.vtu"
ref=$(same improve_cpu $runs "$hewmesh" $D improve s.vtu -o i.vtu)
[[ $(same improve_cpu_t1 1 "$hewmesh" $D --threads 1 improve s.vtu -o i.vtu) == "$ref" ]] \
  || fail "improve: --threads 1 differs"
echo "ok: mesh --flow gho --improve on, smooth, improve ($runs runs and other thread counts)"

OUTS="out/labels.nii.gz out/tet_raw.vtu out/tet.vtu out/hex.vtu"
runref=$(same run_cpu $runs "$hewmesh" $D run image.nii.gz -o out --mesh-step 1 --steps 30)
for t in 1 4; do
  [[ $(same "run_cpu_t$t" 1 "$hewmesh" $D --threads $t run image.nii.gz -o out --mesh-step 1 --steps 30) == "$runref" ]] \
    || fail "run: --threads $t differs from the default"
done
echo "ok: run, $runs runs and at 1 and 4 threads"

# The segmentation (every method; HEWCVT with the bias field): repeated and at 1, 2 and 4 threads, which
# change the speed but not the labels.
OUTS="seg.nii.gz"
for method in hewcvt ewcvt kmeans; do
  ref=$(same "segment_${method}_cpu" 2 "$hewmesh" $D segment big.nii.gz -o seg.nii.gz --method $method)
  for t in 1 2 4; do
    [[ $(same "segment_${method}_t$t" 1 "$hewmesh" $D --threads $t segment big.nii.gz -o seg.nii.gz --method $method) == "$ref" ]] \
      || fail "segment --method $method: --threads $t differs from the default"
  done
done
echo "ok: segment, every method, repeated and at 1, 2, 4 threads"
echo "determinism (cpu): ok"
