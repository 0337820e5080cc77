#!/bin/bash
# hewmesh info / convert on good and bad volume files: bad input gets one line naming the file and what
# was expected, and exit code 2; conversions keep dims, spacing, type and values.
# Usage: bash test_volume_io.sh HEWMESH_BINARY SOURCE_DIR WORK_DIR
set -u
source "$(dirname "$0")/lib.sh"
failures=0

fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# expect_error EXPECTED_PHRASE FILE ARGS...: exit code 2, one stderr line naming FILE and the phrase.
expect_error() {
  local phrase=$1 file=$2
  shift 2
  "$HEWMESH" "$@" > out.txt 2> err.txt
  local rc=$?
  local lines
  lines=$(grep -vc "^Run with --help" err.txt)
  if [ $rc -ne 2 ]; then fail "$* -> exit $rc, expected 2 ($(cat err.txt))"; return; fi
  if [ "$lines" -ne 1 ]; then fail "$* -> $lines lines on stderr, expected 1: $(cat err.txt)"; return; fi
  grep -qF -- "$file" err.txt || fail "$* -> message does not name $file: $(cat err.txt)"
  grep -qF -- "$phrase" err.txt || fail "$* -> message lacks '$phrase': $(cat err.txt)"
}

# A small raw volume: 6x5x4 int16 little-endian, values i*100-1000.
"$PY" - <<'PY' || { echo "python3 needed to make test files"; exit 77; }
import struct
vals = [i * 100 - 1000 for i in range(120)]
open("v.raw", "wb").write(struct.pack("<120h", *vals))
open("v_be.raw", "wb").write(struct.pack(">120h", *vals))
open("labels.raw", "wb").write(bytes([i % 4 for i in range(120)]))
PY

# --- good input -------------------------------------------------------------------------------------
"$HEWMESH" info v.raw --dims 6,5,4 --type int16le --spacing 0.5,0.5,2 --json > info.json 2> err.txt \
  || fail "info on raw: $(cat err.txt)"
"$PY" - <<'PY' || fail "info --json on raw has wrong content: $(cat info.json)"
import json
j = json.load(open("info.json"))
assert j["dims"] == [6, 5, 4], j["dims"]
assert j["spacing"] == [0.5, 0.5, 2], j["spacing"]
assert j["type"] == "int16", j["type"]
assert j["min"] == -1000 and j["max"] == 10900, (j["min"], j["max"])
assert j["format"] == "raw" and j["orientation"] == "RAS"
assert j["distinct_values"] == 120
PY

for out in v.nii v.nii.gz v.nrrd v.nhdr v.mha v.mhd; do
  "$HEWMESH" -q convert v_be.raw "$out" --dims 6,5,4 --type int16be --spacing 0.5,0.5,2 2> err.txt \
    || { fail "convert to $out: $(cat err.txt)"; continue; }
  "$HEWMESH" info "$out" --json > "$out.json" 2> err.txt || { fail "info $out: $(cat err.txt)"; continue; }
  "$PY" - "$out.json" <<'PY' || fail "$out: converted volume differs: $(cat "$out.json")"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["dims"] == [6, 5, 4] and j["type"] == "int16", (j["dims"], j["type"])
assert all(abs(a - b) < 1e-6 for a, b in zip(j["spacing"], [0.5, 0.5, 2])), j["spacing"]
assert j["min"] == -1000 and j["max"] == 10900 and abs(j["mean"] - 4950) < 1e-9
assert j["orientation"] == "RAS", j["orientation"]
PY
done
# Labels listed with counts for integer images.
"$HEWMESH" info labels.raw --dims 6,5,4 --type uint8 > info.txt 2> err.txt || fail "info labels: $(cat err.txt)"
grep -q "4 distinct values" info.txt || fail "info does not list 4 labels: $(cat info.txt)"
grep -qE "^ +3: 30 voxels" info.txt || fail "info lacks the count of label 3: $(cat info.txt)"
# Without FILE, info still reports devices.
"$HEWMESH" --device cpu info > dev.txt 2>&1 || fail "info without FILE failed: $(cat dev.txt)"
grep -q "device choice: cpu" dev.txt || fail "info without FILE does not print devices: $(cat dev.txt)"

# --- bad input: exit 2 and one line naming the file ---------------------------------------------------
expect_error "no such file" missing.nii.gz info missing.nii.gz
mkdir -p adir.nii
expect_error "is a directory" adir.nii info adir.nii
: > empty.nii
expect_error "empty file" empty.nii info empty.nii
expect_error "raw data has 240 bytes but --dims 6x5x5 of int16 needs 300" v.raw info v.raw --dims 6,5,5 --type int16le
expect_error "needs --dims NX,NY,NZ and --type" v.raw info v.raw
head -c 300 v.nii > cut.nii
expect_error "truncated" cut.nii info cut.nii
head -c 200 v.nii.gz > cut.nii.gz
expect_error "corrupt gzip stream" cut.nii.gz convert cut.nii.gz out.nii
[ -e out.nii ] && fail "a failed convert left out.nii behind"
"$PY" -c "
d = bytearray(open('v.nii', 'rb').read()); d[70:72] = (128).to_bytes(2, 'little'); open('rgb.nii', 'wb').write(d)"
expect_error "NIfTI datatype RGB24 (128) is not supported" rgb.nii info rgb.nii
printf 'NRRD0004\ntype: float\ndimension: 3\nsizes: 2 1 1\nendian: little\nencoding: raw\n\n' > nan.nrrd
"$PY" -c "import struct; open('nan.nrrd','ab').write(struct.pack('<2f', float('nan'), 1.0))"
"$HEWMESH" info nan.nrrd > nan.txt 2>&1 || fail "info refuses NaN instead of counting: $(cat nan.txt)"
grep -q "1 NaN/Inf" nan.txt || fail "info does not count NaN voxels: $(cat nan.txt)"
printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 0 4 4\nencoding: raw\n\n' > zero.nrrd
expect_error "invalid NRRD sizes" zero.nrrd info zero.nrrd
printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4000000000 4000000000 4000000000\nencoding: raw\n\nx' > huge.nrrd
expect_error "overflow a 64-bit byte count" huge.nrrd info huge.nrrd
expect_error "--type 'int12le' is not a voxel type" "int12le" info v.raw --dims 6,5,4 --type int12le
expect_error "--dims '6,5': expected three integers" "6,5" info v.raw --dims 6,5 --type int16le
if [ "$(id -u)" -ne 0 ]; then
  cp v.nii locked.nii && chmod 000 locked.nii
  expect_error "Permission denied" locked.nii info locked.nii
fi

# An existing output survives a failed conversion.
cp v.nii keep.nii && before=$(sha256sum < keep.nii)
"$HEWMESH" convert cut.nii keep.nii 2> /dev/null
[ "$(sha256sum < keep.nii)" = "$before" ] || fail "a failed convert changed the existing output"
ls -a | grep -q "hewmesh-tmp" && fail "temporaries left behind: $(ls -a)"

[ $failures -eq 0 ] && echo "all volume I/O CLI checks passed"
exit $((failures > 0))
