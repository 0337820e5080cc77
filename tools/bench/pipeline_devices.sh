#!/usr/bin/env bash
# Per-stage seconds of `hewmesh run` on each compute device, in one run: the engine's CPU reference
# (--device cpu), the default device (a GPU when there is one, else lavapipe) and, when present, a GPU
# forced with --device gpu. Medians over RUNS runs; ratios against the CPU reference.
#   tools/bench/pipeline_devices.sh [HEWMESH] [INPUT] [RUNS] [-- extra hewmesh run options]
# Defaults: build/bin/hewmesh, the default ch2bet input, 3 runs, --flow none --improve off.
set -euo pipefail
hewmesh=${1:-build/bin/hewmesh}
input=${2:-/usr/share/mricron/templates/ch2bet.nii.gz}
runs=${3:-3}
shift $(( $# < 3 ? $# : 3 )) || true
[[ ${1:-} == -- ]] && shift
extra=("$@")
((${#extra[@]})) || extra=(--flow none --improve off)
py=/usr/bin/python3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
devices=(cpu auto)
for ((r = 1; r <= runs; ++r)); do
  for d in "${devices[@]}"; do
    "$hewmesh" --quiet --device "$d" run "$input" -o "$work/$d-$r" "${extra[@]}"
    cp "$work/$d-$r/report.json" "$work/report-$d-$r.json"
    rm -rf "$work/$d-$r"
  done
done
"$py" - "$work" "$runs" "${devices[@]}" <<'PY'
import json, statistics, sys, glob
work, runs, devices = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
rows, names = {}, {}
for d in devices:
    reps = [json.load(open(f"{work}/report-{d}-{r}.json")) for r in range(1, runs + 1)]
    names[d] = reps[0].get("device", d)
    stages = reps[0]["totals"]["stage_seconds"].keys()
    for s in list(stages) + ["total"]:
        vals = [rep["totals"]["seconds"] if s == "total" else rep["totals"]["stage_seconds"].get(s, 0) for rep in reps]
        rows.setdefault(s, {})[d] = statistics.median(vals)
print(f"medians of {runs} runs, seconds (ratio to cpu)")
print("| stage | " + " | ".join(f"{d}: {names[d]}" for d in devices) + " |")
print("|---|" + "---|" * len(devices))
for s, v in rows.items():
    base = v.get("cpu", 0)
    cells = [f"{v[d]:.2f}" + (f" ({v[d] / base:.2f}×)" if d != "cpu" and base > 0 else "") for d in devices]
    print(f"| {s} | " + " | ".join(cells) + " |")
PY
