#!/usr/bin/env bash
# hewmesh.run against hewmesh run on the Quick-start input, interleaved: for each round the command, then
# hewmesh.run on the file path, then hewmesh.run on the nibabel image in memory. Prints one line per run:
#   which round wall_s user_s sys_s maxrss_kb pipeline_s pictures_s
# (pipeline_s: report.json totals.seconds; pictures_s: its pictures stage) and checks that every run
# wrote the same labels and meshes as the first command run.
#   usage: python/bench/run_overhead.sh BUILD_DIR OUT_DIR [ROUNDS [MEMORY_ROUNDS [FIRST_ROUND]]]
# (MEMORY_ROUNDS: in how many of the rounds the in-memory variant runs, default all; FIRST_ROUND: to go on
# with a series in the same OUT_DIR, default 1).
set -euo pipefail
build=$(realpath "$1")
out=$2
rounds=${3:-3}
memory_rounds=${4:-$rounds}
first=${5:-1}
input=/usr/share/mricron/templates/ch2bet.nii.gz
py=/usr/bin/python3
mkdir -p "$out"
export PYTHONPATH=$build/python
report() {  # pipeline seconds and pictures seconds from a run's report.json
  "$py" -c "import json,sys; r=json.load(open(sys.argv[1])); t=r['totals']; print(f\"{t['seconds']:.2f} {t['stage_seconds']['pictures']:.2f}\")" "$1/report.json"
}
one() {  # which round command...
  local which=$1 round=$2 dir=$out/$1_$2
  shift 2
  rm -rf "$dir"
  /usr/bin/time -f "%e %U %S %M" -o "$out/time" "$@" "$dir" > "$out/${which}_${round}.log" 2>&1
  echo "$which $round $(cat "$out/time") $(report "$dir")"
  for f in labels.nii.gz tet_raw.vtu tet.vtu hex.vtu; do
    cmp -s "$dir/$f" "$out/cli_1/$f" || { echo "$which $round: $f differs from cli_1" >&2; exit 1; }
  done
}
for r in $(seq "$first" "$rounds"); do
  one cli "$r" "$build/bin/hewmesh" -q run "$input" -o
  one py_file "$r" "$py" -c "import sys, hewmesh; hewmesh.run(sys.argv[1], sys.argv[2])" "$input"
  if ((r <= memory_rounds)); then
    one py_memory "$r" "$py" -c "import sys, nibabel, hewmesh; hewmesh.run(nibabel.load(sys.argv[1]), sys.argv[2])" "$input"
  fi
done
