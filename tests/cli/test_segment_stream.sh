#!/bin/bash
# hewmesh segment past --memory-limit: an OME-Zarr image whose in-memory segmentation would need more than
# the limit is segmented block by block (pipeline/streamed_segmentation.h) into an OME-Zarr label store
# with a pyramid that python3-zarr reads, agreeing with the in-memory labels on nearly every voxel; the
# report says it streamed; a limit that holds no block, --stream on a NIfTI input and a streamed run to a
# NIfTI output are one-line errors, exit 2, with nothing written.
# Usage: bash test_segment_stream.sh HEWMESH_BINARY SOURCE_DIR WORK_DIR
set -u
source "$(dirname "$0")/lib.sh"
needs_python zarr numpy

# expect_exit CODE CMD...: runs CMD, which must exit CODE with a one-line message on stderr.
expect_exit() {
  local want=$1 rc=0
  shift
  "$@" > /dev/null 2> e.txt || rc=$?
  ((rc == want)) || fail "$*: exit $rc, expected $want ($(cat e.txt))"
  [ "$(grep -c . e.txt)" -eq 1 ] || fail "$*: expected one line on stderr, got: $(cat e.txt)"
}

# A 90x80x70 phantom (504,000 voxels) and its in-memory labels.
"$HEWMESH" -q --device cpu bench segment --dims 90,80,70 --chunk 16 --store st --keep > bench.json 2> err.txt \
  || fail "bench segment: $(cat err.txt)"

# 60 MB is below the in-memory estimate (7.5 bytes per voxel + 64 MB), so this streams, in blocks of whole chunks.
"$HEWMESH" --device cpu segment st/phantom.zarr -o streamed.zarr --memory-limit 60M --chunks 16,16,16 --report r.json \
  > out.txt 2> err.txt || fail "segment --memory-limit 60M: $(cat err.txt)"
grep -q "streamed" err.txt || fail "the run should say it streamed: $(cat err.txt)"
"$PY" - <<'PY' || fail "streamed labels"
import json, zarr, numpy as np
r = json.load(open("r.json"))
s = r["streamed"]
assert s["dims"] == [90, 80, 70], s["dims"]
assert s["blocks"] >= 2 and all(b % 16 == 0 or b == d for b, d in zip(s["block"], s["dims"])), (s["blocks"], s["block"])
assert s["halo"] == 1 + 8 * 1 or s["halo"] == 8, s["halo"]
assert len(s["changed_per_sweep"]) == 8
assert r["sample"]["iterations"] >= 1
assert sum(r["class_voxels"]) == 90 * 80 * 70
root = zarr.open("streamed.zarr", mode="r")
a = root["labels/segmentation/0"]
assert a.shape == (70, 80, 90) and a.chunks == (16, 16, 16) and a.dtype == np.uint8, (a.shape, a.chunks, a.dtype)
streamed = a[:]
assert np.bincount(streamed.ravel(), minlength=4).tolist() == r["class_voxels"]
assert "1" in root["labels/segmentation"], "no pyramid level 1"
l1 = root["labels/segmentation/1"]
assert l1.shape == (35, 40, 45), l1.shape
mem = zarr.open("st/labels.zarr", mode="r")["labels/segmentation/0"][:]
agree = float((mem == streamed).mean())
assert agree > 0.97, f"streamed and in-memory labels agree on {agree:.4f} only"
attrs = dict(root["labels/segmentation"].attrs)
assert "image-label" in attrs and "multiscales" in attrs
PY

# A limit that holds not even one block with its halo: exit 2, one line, nothing written.
expect_exit 2 "$HEWMESH" --device cpu segment st/phantom.zarr -o tiny.zarr --memory-limit 1M
[ ! -e tiny.zarr ] || fail "a refused run left tiny.zarr"
# An existing folder that is not a Zarr store is refused before any work, and left as it was.
mkdir notzarr.zarr && echo kept > notzarr.zarr/file
expect_exit 2 "$HEWMESH" --device cpu segment st/phantom.zarr -o notzarr.zarr --stream
[ "$(cat notzarr.zarr/file)" = kept ] && [ "$(ls notzarr.zarr)" = file ] || fail "the refused run touched notzarr.zarr"
# --stream needs an OME-Zarr input; a streamed run needs an OME-Zarr output.
"$HEWMESH" -q --device cpu convert st/phantom.zarr phantom.nii.gz 2> err.txt || fail "convert: $(cat err.txt)"
expect_exit 2 "$HEWMESH" --device cpu segment phantom.nii.gz -o x.zarr --stream
expect_exit 2 "$HEWMESH" --device cpu segment st/phantom.zarr -o x.nii.gz --stream
[ ! -e x.zarr ] && [ ! -e x.nii.gz ] || fail "a refused run wrote its output"
echo PASS
