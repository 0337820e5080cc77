#!/usr/bin/env bash
# Same input, same output on lavapipe: hewmesh mesh (with --flow gho --improve on), run and segment (every
# method) give byte-identical files over repeated runs. Each is compared with itself: GPU results may
# differ from CPU results within tolerances, not from themselves. The CPU half is test_determinism.sh.
# Usage: test_determinism_gpu.sh HEWMESH SOURCE_DIR WORK_DIR
set -euo pipefail
source "$(dirname "$0")/lib.sh"
has_lavapipe || exit 77
source "$(dirname "$0")/determinism_lib.sh"

D="--device gpu"
runs=3
OUTS="m.vtu"
same mesh_gpu $runs "$hewmesh" $D mesh blobs.nii.gz -o m.vtu --flow gho --improve on > /dev/null
echo "ok: mesh --flow gho --improve on ($runs runs)"
OUTS="out/labels.nii.gz out/tet_raw.vtu out/tet.vtu out/hex.vtu"
same run_gpu $runs "$hewmesh" $D run image.nii.gz -o out --mesh-step 1 --steps 30 > /dev/null
echo "ok: run ($runs runs)"
OUTS="seg.nii.gz"
for method in hewcvt ewcvt kmeans; do
  same "segment_${method}_gpu" 2 "$hewmesh" $D segment big.nii.gz -o seg.nii.gz --method $method > /dev/null
done
echo "ok: segment, every method, repeated"
echo "determinism (gpu): ok"
