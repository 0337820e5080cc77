#!/usr/bin/env bash
set -uo pipefail
# The bad-input table: hostile or mistaken volumes, meshes, options and file-system situations, each run
# through the command that meets it. Every case must end with its expected exit code (2 for bad input or
# a file-system failure, 3 for a missing device, 130 for a signal), never a crash (abort, segfault,
# internal error 70), leave no temporary and no partial output, and leave the files that were in its
# output folder before byte for byte as they were. Writes the table (kind, command, exit code, message)
# to bad_inputs.md in the work folder; to regenerate the dated copy in the repository:
#   HEWMESH_BAD_INPUTS_DOC=docs/benchmarks/bad_inputs.md bash tests/cli/test_bad_inputs.sh build/bin/hewmesh . /tmp/bad_inputs
doc=${HEWMESH_BAD_INPUTS_DOC:+$(realpath -m "$HEWMESH_BAD_INPUTS_DOC")}
source "$(dirname "$0")/lib.sh"
needs_python numpy nibabel

mkdir -p in o
"$py" - <<'PY'
import numpy as np, nibabel as nib, gzip
n = 16; z, y, x = np.mgrid[0:n, 0:n, 0:n]
r = np.sqrt((x - 7.5) ** 2 + (y - 7.5) ** 2 + (z - 7.5) ** 2)
lab = np.where(r < 3.5, 2, np.where(r < 6.5, 1, 0)).astype(np.uint16)
def save(a, name): nib.save(nib.Nifti1Image(a, np.eye(4)), "in/" + name)
save(lab, "labels.nii.gz")
img = (lab * 60.0 + np.random.default_rng(1).normal(0, 5, lab.shape)).astype(np.float32)
save(img, "image.nii.gz")
save(img, "image.nii")
save(lab[:8], "small_labels.nii.gz")
save(np.random.default_rng(2).normal(100, 30, (64, 64, 64)).astype(np.float32), "big_image.nii")
save((lab * 0.5).astype(np.float32), "float_labels.nii.gz")
save(np.where(lab > 0, -1, 0).astype(np.int16), "negative_labels.nii.gz")
save(np.where(lab > 0, 70000, 0).astype(np.int32), "huge_labels.nii.gz")
nan = img.copy(); nan[3, 3, 3] = np.nan; save(nan, "nan.nii.gz")
save(np.zeros((16, 16, 16), np.uint16), "empty_labels.nii.gz")
save(np.where(lab > 0, 300, 0).astype(np.uint16), "labels300.nii.gz")
raw = open("in/image.nii", "rb").read()
open("in/truncated.nii", "wb").write(raw[: len(raw) // 2])
open("in/header_only.nii", "wb").write(raw[:200])
open("in/bad_magic.nii", "wb").write(raw[:344] + b"xxxx" + raw[348:])
h = bytearray(raw); h[42:44] = (0).to_bytes(2, "little"); open("in/zero_dim.nii", "wb").write(h)
h = bytearray(raw); h[42:44] = (30000).to_bytes(2, "little"); h[44:46] = (30000).to_bytes(2, "little"); h[46:48] = (30000).to_bytes(2, "little")
open("in/huge_dims.nii", "wb").write(h)
gz = gzip.compress(raw)
open("in/truncated.nii.gz", "wb").write(gz[: len(gz) // 2])
open("in/corrupt.nii.gz", "wb").write(gz[:20] + bytes(64) + gz[84:])
open("in/text.nii", "w").write("this is not a volume\n")
open("in/empty.nii", "wb").write(b"")
open("in/nosizes.nrrd", "w").write("NRRD0004\ntype: uint8\ndimension: 3\nencoding: raw\n\n")
open("in/detached.nhdr", "w").write("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: raw\ndata file: missing.raw\n")
open("in/badtype.mha", "w").write("ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\nElementType = MET_COMPLEX\nElementDataFile = LOCAL\n")
open("in/nodata.mhd", "w").write("ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\nElementDataFile = missing.raw\n")
open("in/short.raw", "wb").write(bytes(100))
open("in/volume.xyz", "wb").write(bytes(100))
PY
"$hewmesh" -q mesh in/labels.nii.gz -o in/mesh.vtu || fail "could not make the test mesh"
"$hewmesh" -q mesh in/labels.nii.gz -o in/mesh.mesh || fail "could not make the test .mesh"
"$py" - <<'PY'
import re
v = open("in/mesh.vtu").read()
open("in/truncated.vtu", "w").write(v[: len(v) // 2])
open("in/garbage.vtu", "w").write("<?xml version='1.0'?>\n<VTKFile type='UnstructuredGrid'><Piece>garbage</Piece></VTKFile>\n")
open("in/empty.vtu", "w").write("")
m = open("in/mesh.mesh").read().split("\n")
def section(name):
    return next(i for i, l in enumerate(m) if l.strip() == name)
t = section("Tetrahedra")
bad = list(m); f = bad[t + 2].split(); f[0] = "99999999"; bad[t + 2] = " ".join(f)
open("in/index.mesh", "w").write("\n".join(bad))
inv = list(m); f = inv[t + 2].split(); f[0], f[1] = f[1], f[0]; inv[t + 2] = " ".join(f)
open("in/inverted.mesh", "w").write("\n".join(inv))
vx = section("Vertices")
nan = list(m); f = nan[vx + 2].split(); f[0] = "nan"; nan[vx + 2] = " ".join(f)
open("in/nan.mesh", "w").write("\n".join(nan))
open("in/garbage.mesh", "w").write("MeshVersionFormatted 2\nDimension 3\nVertices\nabc\n")
open("in/notets.mesh", "w").write("MeshVersionFormatted 2\nDimension 3\nVertices\n1\n0 0 0 0\nEnd\n")
open("in/surface.stl", "w").write("solid x\nendsolid x\n")
PY
"$hewmesh" -q convert in/labels.nii.gz in/prev.zarr || fail "could not make the previous store"
mkdir -p in/adir.vtu o_dir_missing_parent
printf 'x' > in/afile

rows=()
failures=0
n=0
bad() { echo "FAIL [#$n $kind: $cmd]: $*"; failures=$((failures + 1)); }

# case KIND EXIT COMMAND: runs COMMAND (hewmesh's arguments; $H is hewmesh) with o/ holding prev.vtu,
# prev.json, prev.nii.gz and prev.nhdr/prev.raw.gz ("previous ..."), which the commands' outputs name; the
# message shown is the last line on stderr (progress lines left out).
case_() {
  kind=$1; local want=$2; cmd=$3; n=$((n + 1))
  rm -rf o && mkdir o
  local f
  for f in prev.vtu prev.json prev.nii.gz prev.nhdr prev.raw.gz; do echo "previous $f" > "o/$f"; done
  cp -r in/prev.zarr o/prev.zarr
  touch -r in/labels.nii.gz $(find o/prev.zarr)
  local rc=0
  H=$hewmesh eval "$cmd" > out.txt 2> err.txt || rc=$?
  local msg; msg=$(grep -v '^Run with --help' err.txt | grep -v '^\[' | grep -v '^ *$' | tail -1 | cut -c1-160)
  [[ $rc == "$want" ]] || bad "exit $rc, expected $want: $(head -c 300 err.txt)"
  case $rc in 70 | 134 | 136 | 139) bad "crashed (exit $rc)";; esac
  [[ -n $msg ]] || bad "no message"
  local left; left=$(find . -name '*hewmesh-tmp*' | head -3)
  [[ -z $left ]] && left=$(find o in -newer err.txt -type f 2> /dev/null | head -3)
  [[ -z $left ]] || bad "left behind: $left"
  for f in prev.vtu prev.json prev.nii.gz prev.nhdr prev.raw.gz; do
    echo "previous $f" | cmp -s - "o/$f" || bad "o/$f was replaced or lost"
  done
  diff -r -q in/prev.zarr o/prev.zarr > /dev/null || bad "the store o/prev.zarr was replaced or changed"
  local extra; extra=$(cd o && find . -type f | grep -vxE '\./prev\.(vtu|json|nii\.gz|nhdr|raw\.gz)' | grep -v '^\./prev\.zarr/' | head -3)
  [[ -z $extra ]] || bad "partial output in o/: $extra"
  local shown=${cmd//\$H /hewmesh }
  rows+=("| $n | $kind | \`${shown//|/\\|}\` | $rc | ${msg//|/\\|} |")
}

I=in
# --- volumes -------------------------------------------------------------------------------------------
case_ volume 2 '$H segment in/missing.nii -o o/prev.nii.gz'
case_ volume 2 '$H segment in/empty.nii -o o/prev.nii.gz'
case_ volume 2 '$H segment in/truncated.nii -o o/prev.nii.gz'
case_ volume 2 '$H segment in/header_only.nii -o o/prev.nii.gz'
case_ volume 2 '$H segment in/bad_magic.nii -o o/prev.nii.gz'
case_ volume 2 '$H segment in/zero_dim.nii -o o/prev.nii.gz'
case_ volume 2 '$H segment in/huge_dims.nii -o o/prev.nii.gz'
case_ volume 2 '$H segment in/truncated.nii.gz -o o/prev.nii.gz'
case_ volume 2 '$H segment in/corrupt.nii.gz -o o/prev.nii.gz'
case_ volume 2 '$H segment in/text.nii -o o/prev.nii.gz'
case_ volume 2 '$H segment in -o o/prev.nii.gz'
case_ volume 2 '$H segment in/volume.xyz -o o/prev.nii.gz'
case_ volume 2 '$H convert in/nosizes.nrrd o/prev.nii.gz'
case_ volume 2 '$H convert in/detached.nhdr o/prev.nii.gz'
case_ volume 2 '$H convert in/badtype.mha o/prev.nii.gz'
case_ volume 2 '$H convert in/nodata.mhd o/prev.nii.gz'
case_ volume 2 '$H convert in/short.raw o/prev.nii.gz --dims 10,10,10 --type uint16'
case_ volume 2 '$H convert in/short.raw o/prev.nii.gz'
case_ volume 2 '$H mesh in/float_labels.nii.gz -o o/prev.vtu'
case_ volume 2 '$H mesh in/negative_labels.nii.gz -o o/prev.vtu'
case_ volume 2 '$H mesh in/huge_labels.nii.gz -o o/prev.vtu'
case_ volume 2 '$H mesh in/empty_labels.nii.gz -o o/prev.vtu --report o/prev.json'
case_ volume 2 '$H segment in/nan.nii.gz -o o/prev.nii.gz'
case_ volume 2 '$H segment in/image.nii.gz --mask in/small_labels.nii.gz -o o/prev.nii.gz'
case_ volume 2 '$H evaluate in/labels.nii.gz --truth in/small_labels.nii.gz'
case_ volume 2 '$H convert in/labels300.nii.gz o/prev.nii.gz --output-type uint8'
case_ volume 2 '$H run in/truncated.nii.gz -o o/run'
# --- meshes --------------------------------------------------------------------------------------------
case_ mesh 2 '$H quality in/missing.vtu'
case_ mesh 2 '$H quality in/empty.vtu'
case_ mesh 2 '$H check in/truncated.vtu'
case_ mesh 2 '$H check in/garbage.vtu'
case_ mesh 2 '$H check in/index.mesh'
case_ mesh 2 '$H check in/garbage.mesh'
case_ mesh 2 '$H check in/inverted.mesh'
case_ mesh 2 '$H check in/nan.mesh'
case_ mesh 2 '$H quality in/surface.stl'
case_ mesh 2 '$H improve in/inverted.mesh -o o/prev.vtu --report o/prev.json'
case_ mesh 2 '$H improve in/truncated.vtu -o o/prev.vtu'
case_ mesh 2 '$H smooth in/notets.mesh -o o/prev.vtu'
case_ mesh 2 '$H smooth in/index.mesh -o o/prev.vtu --report o/prev.json'
case_ mesh 2 '$H run in/image.nii.gz -o o/run --from smooth'
# --- options -------------------------------------------------------------------------------------------
case_ option 2 '$H run in/image.nii.gz -o o/run --steps -3'
case_ option 2 '$H run in/image.nii.gz -o o/run --mesh-step 0'
case_ option 2 '$H run in/image.nii.gz -o o/run --mesh-step 17'
case_ option 2 '$H run in/image.nii.gz -o o/run --classes 1'
case_ option 2 '$H run in/image.nii.gz -o o/run --classes 300'
case_ option 2 '$H run in/image.nii.gz -o o/run --max-iter 0'
case_ option 2 '$H run in/image.nii.gz -o o/run --method bogus'
case_ option 2 '$H run in/image.nii.gz -o o/run --flow bogus'
case_ option 2 '$H run in/image.nii.gz -o o/run --from bogus'
case_ option 2 '$H run in/image.nii.gz -o o/run --mesh quad'
case_ option 2 '$H run in/image.nii.gz -o o/run --lambda -1'
case_ option 2 '$H run in/image.nii.gz -o o/run --formats stl'
case_ option 2 '$H segment in/image.nii.gz -o o/prev.nii.gz --classes 0'
case_ option 2 '$H segment in/image.nii.gz -o o/prev.nii.gz --method bogus'
case_ option 2 '$H segment in/image.nii.gz -o o/prev.xyz'
case_ option 2 '$H mesh in/labels.nii.gz -o o/prev.vtu --type quad'
case_ option 2 '$H mesh in/labels.nii.gz -o o/prev.vtu --step 0'
case_ option 2 '$H mesh in/labels.nii.gz -o o/prev.vtu --mass-centre 2'
case_ option 2 '$H mesh in/labels.nii.gz -o o/prev.xyz'
case_ option 2 '$H mesh in/labels.nii.gz -o o/prev.vtu --adaptive --max-level 13'
case_ option 2 '$H mesh in/labels.nii.gz -o o/prev.vtu --type hex --surfaces o/s.stl'
case_ option 2 '$H improve in/mesh.vtu -o o/prev.vtu --max-passes 0'
case_ option 2 '$H improve in/mesh.vtu -o o/prev.vtu --cleanup-targets 2,0,180'
case_ option 2 '$H improve in/mesh.vtu -o o/prev.vtu --volume-budget 1'
case_ option 2 '$H smooth in/mesh.vtu -o o/prev.vtu --flow bogus'
case_ option 2 '$H smooth in/mesh.vtu -o o/prev.vtu --steps -1'
case_ option 2 '$H smooth in/mesh.vtu -o o/prev.vtu --dt 0'
case_ option 2 '$H convert in/image.nii o/prev.nii.gz --output-type bogus'
case_ option 2 '$H --threads 0 segment in/image.nii.gz -o o/prev.nii.gz'
case_ option 2 '$H --device bogus segment in/image.nii.gz -o o/prev.nii.gz'
case_ option 2 '$H segment in/image.nii.gz -o o/prev.nii.gz --frobnicate'
case_ option 2 '$H frobnicate'
case_ option 2 '$H stability in/image.nii.gz --runs 1'
case_ option 2 '$H evaluate in/labels.nii.gz --truth in/labels.nii.gz --truth-map garbage'
# --- the file system -----------------------------------------------------------------------------------
case_ filesystem 2 '$H mesh in/labels.nii.gz -o o/missing/x.vtu'
case_ filesystem 2 '$H mesh in/labels.nii.gz -o in/adir.vtu'
case_ filesystem 2 '$H mesh in/labels.nii.gz -o in/afile/x.vtu'
case_ filesystem 2 '$H mesh in/labels.nii.gz -o o/prev.vtu --report o/missing/r.json'
case_ filesystem 2 '$H mesh in/labels.nii.gz -o o/prev.vtu --report in/adir.vtu'
case_ filesystem 2 '$H mesh in/labels.nii.gz -o o/prev.vtu --surfaces o/missing/s.stl --report o/prev.json'
case_ filesystem 2 '$H mesh in/labels.nii.gz -o o/prev.vtu --type hex --report o/missing/r.json'
case_ filesystem 2 '$H improve in/mesh.vtu -o o/prev.vtu --max-passes 1 --report o/missing/r.json'
case_ filesystem 2 '$H smooth in/mesh.vtu -o o/prev.vtu --steps 2 --report o/missing/r.json'
case_ filesystem 2 '$H segment in/image.nii.gz -o o/prev.nii.gz --max-iter 2 --report o/missing/r.json'
case_ filesystem 2 '$H segment in/image.nii.gz -o o/prev.zarr --max-iter 2 --report o/missing/r.json'
case_ filesystem 2 '$H convert in/image.nii o/missing/x.nii.gz'
case_ filesystem 2 '$H run in/image.nii.gz -o in/afile'
case_ filesystem 2 '(trap "" XFSZ; ulimit -f 16; exec $H mesh in/labels.nii.gz -o o/prev.vtu --report o/prev.json)'
case_ filesystem 2 '(trap "" XFSZ; ulimit -f 16; exec $H convert in/big_image.nii o/prev.nhdr)'
case_ filesystem 2 '(trap "" XFSZ; ulimit -f 16; exec $H segment in/big_image.nii -o o/prev.nii.gz --max-iter 2 --report o/prev.json)'
# --- devices and signals -------------------------------------------------------------------------------
case_ device 3 'VK_ICD_FILENAMES=/nonexistent VK_DRIVER_FILES=/nonexistent $H --device gpu segment in/image.nii.gz -o o/prev.nii.gz'
case_ device 3 'VK_ICD_FILENAMES=/nonexistent VK_DRIVER_FILES=/nonexistent $H --device gpu smooth in/mesh.vtu -o o/prev.vtu'
case_ signal 130 '(sleep 1.5; kill -INT $(cat pid)) & sh -c "echo \$\$ > pid; exec $H mesh in/labels.nii.gz -o o/prev.vtu --flow gho --steps 1000000 --report o/prev.json"'
case_ signal 130 '(sleep 1.5; kill -TERM $(cat pid)) & sh -c "echo \$\$ > pid; exec $H smooth in/mesh.vtu -o o/prev.vtu --steps 1000000 --report o/prev.json"'

table=$(printf '%s\n' "${rows[@]}")
{
  echo "# The bad-input table"
  echo
  echo "$(date -u +%Y-%m-%d): $n cases run by tests/cli/test_bad_inputs.sh (also a ctest, \`cli: test_bad_inputs\`), hewmesh $("$hewmesh" --version | awk '{print $2}')."
  echo "Each case must give its exit code (2: bad input or a file-system failure, 3: no device, 130: a signal),"
  echo "no crash, no temporary or partial file, and leave the files already in its output folder (o/prev.*) intact."
  echo "The message is the last line on stderr. Regenerate with"
  echo
  echo '    HEWMESH_BAD_INPUTS_DOC=docs/benchmarks/bad_inputs.md bash tests/cli/test_bad_inputs.sh build/bin/hewmesh . /tmp/bad_inputs'
  echo
  echo "| # | kind | command | exit | message |"
  echo "|---|------|---------|------|---------|"
  echo "$table"
} > bad_inputs.md
[[ -n $doc ]] && cp bad_inputs.md "$doc"
echo "$n cases, $failures failed"
[[ $n -ge 60 ]] || fail "only $n cases (expected at least 60)"
[[ $failures == 0 ]] || exit 1
echo OK
