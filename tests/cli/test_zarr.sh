#!/bin/bash
# OME-Zarr on the command line: convert writes a .zarr with the chosen chunks and compressor, info shows
# its metadata (format, chunks, compressor, levels), segment writes labels/ into a .zarr, mesh reads it,
# and malformed stores are exit 2 with one line naming the store, the key and what is wrong.
# Usage: bash test_zarr.sh HEWMESH_BINARY SOURCE_DIR WORK_DIR
set -u
source "$(dirname "$0")/lib.sh"
failures=0

fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# expect_error PHRASE NAME ARGS...: exit code 2, one stderr line naming NAME and containing PHRASE.
expect_error() {
  local phrase=$1 name=$2
  shift 2
  "$HEWMESH" "$@" > out.txt 2> err.txt
  local rc=$?
  local lines
  lines=$(grep -vc "^Run with --help" err.txt)
  if [ $rc -ne 2 ]; then fail "$* -> exit $rc, expected 2 ($(cat err.txt))"; return; fi
  if [ "$lines" -ne 1 ]; then fail "$* -> $lines lines on stderr, expected 1: $(cat err.txt)"; return; fi
  grep -qF -- "$name" err.txt || fail "$* -> message does not name $name: $(cat err.txt)"
  grep -qF -- "$phrase" err.txt || fail "$* -> message lacks '$phrase': $(cat err.txt)"
}

# A 40x36x30 uint8 volume: three nested boxes of grey levels 40, 120, 200 with a little texture.
"$PY" - <<'PY' || { echo "python3 needed to make test files"; exit 77; }
data = bytearray()
for z in range(30):
    for y in range(36):
        for x in range(40):
            inner = 10 <= x < 30 and 9 <= y < 27 and 8 <= z < 22
            core = 16 <= x < 24 and 14 <= y < 22 and 12 <= z < 18
            data.append((200 if core else 120 if inner else 40) + (x * 7 + y * 3 + z) % 5)
open("v.raw", "wb").write(bytes(data))
PY

# --- convert and info -------------------------------------------------------------------------------
"$HEWMESH" -q convert v.raw v.zarr --dims 40,36,30 --type uint8 --spacing 0.5,0.5,1 --chunks 16,16,8 \
  --compressor zstd 2> err.txt || fail "convert to .zarr: $(cat err.txt)"
[ -f v.zarr/.zgroup ] && [ -f v.zarr/0/.zarray ] && [ -f v.zarr/0/3/2/2 ] || fail "v.zarr lacks .zgroup, 0/.zarray or chunk 0/3/2/2: $(find v.zarr | head)"
"$HEWMESH" info v.zarr --json > info.json 2> err.txt || fail "info v.zarr: $(cat err.txt)"
"$PY" - <<'PY' || fail "info --json on v.zarr has wrong content: $(cat info.json)"
import json
j = json.load(open("info.json"))
assert j["format"] == "ome-zarr 0.4", j["format"]
assert j["dims"] == [40, 36, 30] and j["type"] == "uint8", (j["dims"], j["type"])
assert j["spacing"] == [0.5, 0.5, 1], j["spacing"]
assert j["chunks"] == [16, 16, 8], j["chunks"]
assert j["compressor"] == "zstd level 1", j["compressor"]
assert j["levels"] == [[40, 36, 30]], j["levels"]
assert j["min"] == 40 and j["max"] == 204, (j["min"], j["max"])
PY
"$HEWMESH" info v.zarr > info.txt 2> err.txt || fail "info v.zarr (text): $(cat err.txt)"
grep -q "^format: *ome-zarr 0.4" info.txt && grep -q "^chunks: *16 x 16 x 8 voxels, compressor zstd level 1" info.txt \
  && grep -q "^levels: *1: 40x36x30" info.txt || fail "info text lacks format/chunks/levels: $(cat info.txt)"
# Back to NIfTI: the same voxels.
"$HEWMESH" -q convert v.zarr back.nii 2> err.txt || fail "convert .zarr to .nii: $(cat err.txt)"
"$HEWMESH" info back.nii --json > back.json 2> /dev/null
"$PY" -c "
import json; a = json.load(open('info.json')); b = json.load(open('back.json'))
assert a['histogram'] == b['histogram'] and a['mean'] == b['mean'] and a['labels'] == b['labels']" \
  || fail "v.zarr -> back.nii changed the voxels"
# Default compressor and a pyramid.
"$HEWMESH" -q convert v.raw p.zarr --dims 40,36,30 --type uint8 --pyramid-levels 3 2> err.txt || fail "convert with levels: $(cat err.txt)"
grep -q '"cname": "lz4"' p.zarr/0/.zarray && [ -f p.zarr/2/.zarray ] || fail "p.zarr: not blosc-lz4 or no level 2"

# --- segment to .zarr, mesh from .zarr --------------------------------------------------------------
"$HEWMESH" -q --device cpu segment v.zarr -o seg.zarr -L 3 --max-iter 5 --compressor blosc-zstd --chunks 32,32,32 \
  2> err.txt || fail "segment to .zarr: $(cat err.txt)"
[ -f seg.zarr/labels/.zattrs ] && grep -q '"image-label"' seg.zarr/labels/segmentation/.zattrs \
  || fail "seg.zarr has no labels group with image-label"
"$HEWMESH" info seg.zarr --json > seg.json 2> err.txt || fail "info seg.zarr: $(cat err.txt)"
"$PY" -c "
import json; j = json.load(open('seg.json'))
assert j['label_images'] == ['segmentation'] and j['distinct_values'] == 3, j
assert j['compressor'].startswith('blosc zstd'), j['compressor']" || fail "seg.zarr info: $(cat seg.json)"
# Labels added to the input's own store.
cp -r v.zarr both.zarr
"$HEWMESH" -q --device cpu segment both.zarr -o both.zarr -L 3 --max-iter 5 2> err.txt || fail "segment into the input store: $(cat err.txt)"
"$HEWMESH" info both.zarr --json > both.json 2> /dev/null
"$PY" -c "
import json; j = json.load(open('both.json'))
assert j['label_images'] == ['segmentation'] and j['max'] == 204, j" || fail "both.zarr lost its image or labels: $(cat both.json)"
"$HEWMESH" -q mesh seg.zarr -o seg.vtu 2> err.txt || fail "mesh from .zarr labels: $(cat err.txt)"
[ -s seg.vtu ] || fail "mesh wrote no seg.vtu"

# --- bad options and malformed stores: exit 2, one line ---------------------------------------------
expect_error "--compressor 'lzma' is not a compressor" lzma convert v.zarr o.zarr --compressor lzma
expect_error "--chunks '16,16': expected three integers" "16,16" convert v.zarr o.zarr --chunks 16,16
mkdir -p empty.zarr
expect_error "missing" empty.zarr info empty.zarr
mkbad() {  # mkbad NAME: a copy of v.zarr to break
  rm -rf "$1" && cp -r v.zarr "$1"
}
mkbad badjson.zarr && printf '{"zarr_format": 2,' > badjson.zarr/0/.zarray
expect_error "0/.zarray: not valid JSON" badjson.zarr info badjson.zarr
mkbad codec.zarr && sed -i 's/"zstd"/"lzma"/' codec.zarr/0/.zarray
expect_error "0/.zarray: unknown codec 'lzma'" codec.zarr info codec.zarr
mkbad dtype.zarr && sed -i 's/"|u1"/"<c8"/' dtype.zarr/0/.zarray
expect_error "0/.zarray: dtype \"<c8\" is not supported" dtype.zarr info dtype.zarr
mkbad huge.zarr && "$PY" - <<'PY'
import json; p = "huge.zarr/0/.zarray"; j = json.load(open(p)); j["shape"] = [4000000000, 4000000000, 4000000000]; json.dump(j, open(p, "w"))
PY
expect_error "overflows 64 bits" huge.zarr info huge.zarr
mkbad attrs.zarr && printf '{"multiscales": ' > attrs.zarr/.zattrs
expect_error ".zattrs: not valid JSON" attrs.zarr info attrs.zarr
mkbad noattrs.zarr && rm noattrs.zarr/.zattrs
expect_error ".zattrs: missing" noattrs.zarr info noattrs.zarr
mkbad trunc.zarr && head -c 20 v.zarr/0/1/1/1 > trunc.zarr/0/1/1/1
expect_error "0/1/1/1: corrupt or truncated zstd chunk" trunc.zarr info trunc.zarr
"$HEWMESH" -q convert v.raw small.zarr --dims 40,36,30 --type uint8 --chunks 8,8,8 --compressor zstd 2> /dev/null
mkbad size.zarr && cp small.zarr/0/0/0/0 size.zarr/0/0/0/0
expect_error "0/0/0/0: chunk decodes to" size.zarr info size.zarr
mkbad shape.zarr && sed -i 's/"chunks": \[/"chunks": [2, /' shape.zarr/0/.zarray
expect_error "0/.zarray: \"chunks\" has 4 entries" shape.zarr info shape.zarr
# A failed write leaves no store and no temporary behind; a folder that is not a store is never replaced.
expect_error "corrupt or truncated" trunc.zarr convert trunc.zarr out.zarr
[ -e out.zarr ] && fail "a failed convert left out.zarr behind"
mkdir -p mine.zarr && echo keep > mine.zarr/notes.txt
expect_error "not a Zarr store" mine.zarr convert v.zarr mine.zarr
[ -f mine.zarr/notes.txt ] || fail "convert replaced a folder that was not a Zarr store"
ls -a | grep -q "hewmesh-tmp" && fail "temporaries left behind: $(ls -a | grep hewmesh-tmp)"

[ $failures -eq 0 ] && echo "all OME-Zarr CLI checks passed"
exit $((failures > 0))
