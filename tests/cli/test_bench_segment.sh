#!/bin/bash
# hewmesh bench segment: a 48³ phantom end to end prints one JSON line with every field, an SA above 0.85
# (a broken phantom, segmentation or scoring fails here), removes its stores unless --keep, and refuses a
# bad size with exit 2. Not a timing test: the seconds are only checked to be there.
# Usage: bash test_bench_segment.sh HEWMESH_BINARY SOURCE_DIR WORK_DIR
set -u
source "$(dirname "$0")/lib.sh"

"$HEWMESH" --device cpu bench segment --size 48 --store run > out.json 2> err.txt || fail "bench segment: $(cat err.txt)"
[ "$(wc -l < out.json)" -eq 1 ] || fail "expected one JSON line, got: $(cat out.json)"
"$PY" - out.json <<'PY' || fail "bench segment JSON: $(cat out.json)"
import json, sys
j = json.load(open(sys.argv[1]))
fields = ["bench", "dims", "voxels", "chunk", "noise_percent", "inu_percent", "seed", "device", "generate_seconds",
          "read_seconds", "segment_seconds", "write_seconds", "score_seconds", "iterations", "converged",
          "voxel_iterations_per_second", "peak_rss_bytes", "peak_rss_bytes_by_phase", "bytes_per_voxel", "sa",
          "brain_voxels", "tissue_sa", "tissue_voxels", "image_store_bytes"]
missing = [f for f in fields if f not in j]
assert not missing, f"missing fields {missing}"
assert j["bench"] == "segment" and j["dims"] == [48, 48, 48] and j["voxels"] == 48 ** 3 and j["chunk"] == 64
assert sorted(j["peak_rss_bytes_by_phase"]) == ["generate", "read", "score", "segment", "write"]
assert j["peak_rss_bytes"] == max(j["peak_rss_bytes_by_phase"].values()) > 0
assert abs(j["bytes_per_voxel"] - j["peak_rss_bytes"] / j["voxels"]) < 1e-9
assert j["iterations"] >= 1
assert abs(j["voxel_iterations_per_second"] - j["voxels"] * j["iterations"] / j["segment_seconds"]) < 1e-6 * j["voxel_iterations_per_second"]
assert sum(j["tissue_voxels"]) == j["voxels"] and j["brain_voxels"] == j["voxels"] - j["tissue_voxels"][0]
assert len(j["tissue_sa"]) == 3
assert j["sa"] > 0.85, f"SA {j['sa']}"
assert "store" not in j
PY
[ -d run ] && [ -z "$(ls -A run)" ] || fail "without --keep the stores should be gone: $(ls -A run)"

# --keep: both stores stay, and segment's labels store names the phantom's dims.
"$HEWMESH" -q --device cpu bench segment --dims 40,30,20 --chunk 16 --store kept --keep > keep.json 2> err.txt \
  || fail "bench segment --keep: $(cat err.txt)"
"$HEWMESH" info kept/phantom.zarr > info.txt 2>&1 || fail "info phantom.zarr: $(cat info.txt)"
grep -q "40 x 30 x 20\|40x30x20\|40, 30, 20" info.txt || fail "info does not show dims 40x30x20: $(cat info.txt)"
[ -d kept/labels.zarr ] || fail "--keep: labels.zarr missing"
"$PY" -c "import json,sys; j=json.load(open('keep.json')); assert j['store'].endswith('kept') and j['dims']==[40,30,20], j" \
  || fail "--keep JSON: $(cat keep.json)"

"$HEWMESH" bench segment --size 0 > /dev/null 2> err.txt
rc=$?
[ $rc -eq 2 ] || fail "--size 0: exit $rc, expected 2 ($(cat err.txt))"
echo "bench segment: OK"
