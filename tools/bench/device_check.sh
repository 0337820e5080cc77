#!/usr/bin/env bash
# The GPU check, for a machine with a real GPU (run from the repository root; about 5–8 minutes):
# builds hewmesh, runs the GPU tests (host: GPU against the CPU reference, validation layers on), then the
# benchmarks that compare devices in one session — the per-stage seconds of `hewmesh run` on the CPU
# reference and on the GPU, the segmentation alone (every method) on both, the reduction kernels and the
# GHO flow — and writes everything to $OUT (default /tmp/device_check): summary.md plus the raw logs.
# Every step has its own time limit, and a failing step is recorded and the next one runs.
#   tools/bench/device_check.sh [INPUT]     (default: the Quick start's ch2bet, else a generated head-sized volume)
set -uo pipefail
OUT=${OUT:-/tmp/device_check}
mkdir -p "$OUT"
SRC=$(pwd)
BUILD=${BUILD:-build-device}
JOBS=${JOBS:-$(nproc)}
summary=$OUT/summary.md
echo "# device_check $(date -u +%FT%TZ), commit $(git rev-parse --short HEAD 2>/dev/null || echo '?')" > "$summary"
step() {  # step NAME SECONDS CMD...: runs CMD with a limit, output to $OUT/NAME.log, one summary line
  local name=$1 limit=$2; shift 2
  local t0=$SECONDS rc=0
  timeout "$limit" "$@" > "$OUT/$name.log" 2>&1 || rc=$?
  echo "- $name: exit $rc in $((SECONDS - t0)) s" | tee -a "$summary"
  return $rc
}
{ nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv 2>&1 || true; nproc; } > "$OUT/machine.txt"

step configure 120 cmake -S "$SRC" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DHEWMESH_BUILD_VIEWER=OFF \
  -DHEWMESH_BUILD_PYTHON=OFF || { cat "$OUT/configure.log" | tail -20; exit 1; }
step build 300 cmake --build "$BUILD" -j"$JOBS" --target hewmesh test_host || { tail -30 "$OUT/build.log"; exit 1; }
H=$BUILD/bin/hewmesh
step devices 30 "$H" info
cp "$OUT/devices.log" "$OUT/devices.txt"
step gpu_tests 150 "$BUILD/bin/test_host" --reporter compact

input=${1:-/usr/share/mricron/templates/ch2bet.nii.gz}
if [[ ! -f $input ]]; then  # a head-sized volume with three nested tissues and noise, made by hewmesh-free code
  input=$OUT/generated.nii
  /usr/bin/python3 - "$input" <<'PY' || { echo "- no input and no numpy/nibabel to make one" >> "$summary"; exit 1; }
import sys, numpy as np, nibabel as nib
z, y, x = np.mgrid[0:181, 0:217, 0:181].astype(np.float32)
r = np.sqrt(((x - 90) / 70) ** 2 + ((y - 108) / 90) ** 2 + ((z - 90) / 70) ** 2)
img = np.where(r < 0.55, 110.0, np.where(r < 0.8, 75.0, np.where(r < 1.0, 35.0, 0.0)))
img += np.random.default_rng(1).normal(0, 6, img.shape) * (r < 1.0)
nib.save(nib.Nifti1Image(img.astype(np.float32).transpose(2, 1, 0), np.eye(4)), sys.argv[1])
PY
fi
echo "- input: $input" >> "$summary"

# Segmentation alone: 3 runs per method and device, interleaved; wall seconds from the report.
seg() {
  for r in 1 2 3; do
    for d in cpu gpu; do
      for m in hewcvt ewcvt kmeans; do
        "$H" --quiet --device $d segment "$input" -o "$OUT/seg-$d-$m.nii.gz" --method $m --report "$OUT/seg-$d-$m-$r.json" || return 1
      done
    done
  done
  /usr/bin/python3 - "$OUT" <<'PY'
import json, statistics, sys, glob
out = sys.argv[1]
print("| method | cpu s (median of 3) | gpu s (median of 3) | cpu/gpu |")
print("|---|---:|---:|---:|")
for m in ("hewcvt", "ewcvt", "kmeans"):
    t = {d: statistics.median(json.load(open(f"{out}/seg-{d}-{m}-{r}.json")).get("seconds", float("nan")) for r in (1, 2, 3))
         for d in ("cpu", "gpu")}
    print(f"| {m} | {t['cpu']:.2f} | {t['gpu']:.2f} | {t['cpu'] / t['gpu']:.2f} |")
PY
}
step segmentation 180 seg && cat "$OUT/segmentation.log" >> "$summary"
# Labels equal between devices (voxels that differ, per method).
for m in hewcvt ewcvt kmeans; do
  [[ -f $OUT/seg-cpu-$m.nii.gz && -f $OUT/seg-gpu-$m.nii.gz ]] || continue
  "$H" --quiet evaluate "$OUT/seg-gpu-$m.nii.gz" --truth "$OUT/seg-cpu-$m.nii.gz" > "$OUT/agree-$m.log" 2>&1 \
    && echo "- $m gpu vs cpu labels: $(grep -m1 -i 'SA\|accuracy' "$OUT/agree-$m.log")" >> "$summary"
done
# The pipeline per stage on both devices (the Quick start's settings), 2 runs each.
step pipeline 240 bash tools/bench/pipeline_devices.sh "$H" "$input" 2 -- --mesh tet,hex \
  && cat "$OUT/pipeline.log" >> "$summary"
step bench_reduce 60 "$H" bench reduce && tail -3 "$OUT/bench_reduce.log" >> "$summary"
step bench_gho 120 "$H" bench gho && tail -3 "$OUT/bench_gho.log" >> "$summary"
cat "$summary"
