#!/bin/bash
# Hostile input files: truncated, corrupt and lying mesh files of every format, and volume headers that
# claim more than the file or the machine holds. Each must give exit 2 and one stderr line naming the
# file (and, for mesh files, the line or byte of the problem), never a crash, and leave no output behind.
# Good files of every format (ours and meshio's) must read to the same mesh.
# Usage: bash test_bad_files.sh HEWMESH_BINARY SOURCE_DIR WORK_DIR
set -u
source "$(dirname "$0")/lib.sh"
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# expect_error PHRASE FILE ARGS...: exit code 2, exactly one stderr line naming FILE and PHRASE.
expect_error() {
  local phrase=$1 file=$2
  shift 2
  "$HEWMESH" "$@" > out.txt 2> err.txt
  local rc=$?
  local lines
  lines=$(grep -vc "^Run with --help" err.txt)
  if [ $rc -ne 2 ]; then fail "$* -> exit $rc, expected 2 ($(head -c 300 err.txt))"; return; fi
  if [ "$lines" -ne 1 ]; then fail "$* -> $lines lines on stderr, expected 1: $(head -c 300 err.txt)"; return; fi
  grep -qF -- "$file" err.txt || fail "$* -> message does not name $file: $(cat err.txt)"
  grep -qF -- "$phrase" err.txt || fail "$* -> message lacks '$phrase': $(cat err.txt)"
}

"$PY" - <<'PY' || { echo "python3 is needed to make the test files"; exit 77; }
b = bytearray()
for z in range(6):
    for y in range(6):
        for x in range(7):
            b.append(1 if 1 <= x < 6 and 1 <= y < 5 and 1 <= z < 5 else 0)
            if 3 <= x < 5 and 2 <= y < 4 and 2 <= z < 4: b[-1] = 2
open("labels.raw", "wb").write(b)
PY
RAW="--dims 7,6,6 --raw-type uint8"
for kind in tet hex; do
  for ext in vtu msh mesh inp; do
    "$HEWMESH" -q mesh labels.raw $RAW --type $kind -o $kind.$ext 2> err.txt || fail "mesh -o $kind.$ext: $(cat err.txt)"
  done
done

# --- the three crashes of issue 26 -------------------------------------------------------------------
printf '<VTKFile' > t.vtu
expect_error "line 1: unterminated <VTKFile> tag" t.vtu check t.vtu
sed 's/NumberOfPoints="[0-9]*"/NumberOfPoints="x"/' tet.vtu > np.vtu
expect_error 'NumberOfPoints="x", expected an integer' np.vtu check np.vtu
# A second Vertices section after the cells: refused at its line, not read past the first one's end.
{ cat tet.mesh | grep -v '^End'; printf 'Vertices\n1\n5 5 5 0\nEnd\n'; } > twice.mesh
line=$(grep -n '^Vertices' twice.mesh | tail -1 | cut -d: -f1)
expect_error "line $line: a second Vertices section; the first is at line 3" twice.mesh smooth twice.mesh -o out.vtu
[ -e out.vtu ] && fail "a refused smooth left out.vtu behind"

# --- every format written by hewmesh reads back as the same mesh --------------------------------------
for kind in tet hex; do
  "$HEWMESH" quality $kind.vtu > q_ref.txt 2> err.txt || fail "quality $kind.vtu: $(cat err.txt)"
  for ext in msh mesh inp; do
    "$HEWMESH" quality $kind.$ext > q.txt 2> err.txt || { fail "quality $kind.$ext: $(cat err.txt)"; continue; }
    diff <(sed 1d q_ref.txt) <(sed 1d q.txt) > /dev/null || fail "$kind.$ext reads differently from $kind.vtu: $(diff q_ref.txt q.txt)"
    "$HEWMESH" -q check $kind.$ext > /dev/null 2> err.txt || fail "check $kind.$ext: $(cat err.txt)"
  done
done

# --- hostile mesh files ---------------------------------------------------------------------------------
"$PY" - <<'PY' || fail "cannot make the bad mesh files"
import re
vtu = open("tet.vtu").read()
msh = open("tet.msh").read()
medit = open("tet.mesh").read()
inp = open("tet.inp").read()
def put(name, text): open(name, "w").write(text)
def putb(name, data): open(name, "wb").write(data)
# VTU
put("cut.vtu", vtu[: len(vtu) // 2])
put("badb64.vtu", re.sub(r'(format="binary">\s*)(\S)', r'\1!', vtu, count=1))
put("polydata.vtu", vtu.replace('type="UnstructuredGrid"', 'type="PolyData"', 1))
put("twopieces.vtu", vtu.replace("</Piece>", "</Piece><Piece NumberOfPoints=\"0\" NumberOfCells=\"0\"></Piece>", 1))
put("lz4.vtu", vtu.replace('header_type="UInt64"', 'header_type="UInt64" compressor="vtkLZ4DataCompressor"', 1))
put("mismatch.vtu", vtu.replace("</DataArray>\n      </Points>", "</DataArray>\n      </Cells>", 1))
put("morepoints.vtu", re.sub(r'NumberOfPoints="(\d+)"', lambda m: 'NumberOfPoints="%d"' % (int(m.group(1)) + 1), vtu, count=1))
put("hugecells.vtu", re.sub(r'NumberOfCells="(\d+)"', 'NumberOfCells="2000000000"', vtu, count=1))
put("asciibad.vtu", '<VTKFile type="UnstructuredGrid"><UnstructuredGrid><Piece NumberOfPoints="1" NumberOfCells="0">'
    '<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">0 0 zero</DataArray></Points>'
    '</Piece></UnstructuredGrid></VTKFile>')
put("asciinan.vtu", '<VTKFile type="UnstructuredGrid"><UnstructuredGrid><Piece NumberOfPoints="1" NumberOfCells="0">'
    '<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">0 nan 0</DataArray></Points>'
    '</Piece></UnstructuredGrid></VTKFile>')
put("appendedoff.vtu", '<VTKFile type="UnstructuredGrid" header_type="UInt32"><UnstructuredGrid><Piece NumberOfPoints="1" NumberOfCells="0">'
    '<Points><DataArray type="Float64" NumberOfComponents="3" format="appended" offset="99"/></Points>'
    '</Piece></UnstructuredGrid><AppendedData encoding="raw">_\x18\x00\x00\x00</AppendedData></VTKFile>')
put("appendedshort.vtu", '<VTKFile type="UnstructuredGrid" header_type="UInt32"><UnstructuredGrid><Piece NumberOfPoints="1" NumberOfCells="0">'
    '<Points><DataArray type="Float64" NumberOfComponents="3" format="appended" offset="0"/></Points>'
    '</Piece></UnstructuredGrid><AppendedData encoding="raw">_\x18\x00\x00\x00abc</AppendedData></VTKFile>')
# Gmsh 4.1
lines = msh.split("\n")
n = lines.index("$Elements")
put("badnode.msh", "\n".join(lines[: n + 3] + [re.sub(r" \d+$", " 999999", lines[n + 3])] + lines[n + 4 :]))
put("nonnumber.msh", msh.replace("$Nodes\n", "$Nodes\nfour ", 1))
put("cut.msh", msh[: len(msh) // 2])
put("v40.msh", msh.replace("4.1 0 8", "4.0 0 8", 1))
put("twice.msh", msh + "$Nodes\n0 0 0 0\n$EndNodes\n")
put("prism.msh", re.sub(r"\n3 (\d+) 4 ", r"\n3 \1 6 ", msh, count=1))
k = lines.index("$Nodes")
dup = lines[:]
dup[k + 4] = "1"  # the second node tag repeats the first
put("dupnode.msh", "\n".join(dup))
# Medit
put("outofrange.mesh", re.sub(r"(Tetrahedra\n\d+\n)\d+", r"\g<1>999999", medit, count=1))
put("bigcount.mesh", re.sub(r"Vertices\n\d+", "Vertices\n2000000000", medit, count=1))
put("cells_first.mesh", "MeshVersionFormatted 2\nDimension 3\nTetrahedra\n1\n1 2 3 4 1\nEnd\n")
put("mixed.mesh", medit.replace("End\n", "Hexahedra\n1\n1 2 3 4 5 6 7 8 1\nEnd\n"))
put("badref.mesh", re.sub(r"(Tetrahedra\n\d+\n\d+ \d+ \d+ \d+ )\d+", r"\g<1>70000", medit, count=1))
put("unknown.mesh", medit.replace("Dimension 3", "Dimension 3\nBananas 2", 1))
put("dim2.mesh", medit.replace("Dimension 3", "Dimension 2", 1))
# Abaqus
put("badnum.inp", inp.replace("\n1, ", "\n1, x", 1))
put("missingnode.inp", re.sub(r"(\*Element[^\n]*\n\d+, )\d+", r"\g<1>424242", inp, count=1))
put("c3d10.inp", inp.replace("type=C3D4", "type=C3D10", 1))
put("nonodes.inp", "*Heading\n nothing\n")
put("dupnode.inp", inp.replace("\n2, ", "\n1, ", 1))
put("include.inp", "*INCLUDE, INPUT=other.inp\n" + inp)
put("badset.inp", inp.replace("elset=MAT_1", "elset=MAT_99999", 1))
put("mixed.inp", inp + "*Element, type=C3D8\n999, 1, 2, 3, 4, 5, 6, 7, 8\n")
PY
expect_error "unterminated <DataArray> element" cut.vtu check cut.vtu
expect_error "invalid base64 character" badb64.vtu check badb64.vtu
expect_error "expected UnstructuredGrid" polydata.vtu check polydata.vtu
expect_error "several Pieces are not supported" twopieces.vtu check twopieces.vtu
expect_error "vtkLZ4DataCompressor is not supported" lz4.vtu check lz4.vtu
expect_error "does not match <Points>" mismatch.vtu check mismatch.vtu
expect_error "DataArray 'Points' (line 6) holds 8784 bytes, expected 8808" morepoints.vtu check morepoints.vtu
expect_error "DataArray 'types' (line 17) holds 1280 bytes, expected 2000000000" hugecells.vtu check hugecells.vtu
expect_error "line 1: expected a value of DataArray" asciibad.vtu check asciibad.vtu
expect_error "found 'nan'" asciinan.vtu check asciinan.vtu
expect_error "expected a position within the appended data" appendedoff.vtu check appendedoff.vtu
expect_error "truncated" appendedshort.vtu check appendedshort.vtu
expect_error "element uses node 999999, which \$Nodes does not define" badnode.msh check badnode.msh
expect_error "found 'four'" nonnumber.msh check nonnumber.msh
expect_error "line" cut.msh check cut.msh
expect_error "Gmsh format 4.0 is not supported" v40.msh check v40.msh
expect_error "a second \$Nodes section" twice.msh check twice.msh
expect_error "Gmsh element type 6 is not supported" prism.msh check prism.msh
expect_error "node tag 1 appears twice" dupnode.msh check dupnode.msh
expect_error "vertex 999999 is out of range" outofrange.mesh check outofrange.mesh
expect_error "Vertices count 2000000000 needs at least" bigcount.mesh check bigcount.mesh
expect_error "line 3: Tetrahedra before Vertices" cells_first.mesh check cells_first.mesh
expect_error "both tetrahedra and hexahedra" mixed.mesh check mixed.mesh
expect_error "reference 70000 is not a material label" badref.mesh check badref.mesh
expect_error "unknown Medit section 'Bananas'" unknown.mesh check unknown.mesh
expect_error "Dimension 2" dim2.mesh check dim2.mesh
expect_error "expected a coordinate" badnum.inp check badnum.inp
expect_error "element uses node 424242" missingnode.inp check missingnode.inp
expect_error "element type C3D10 is not supported" c3d10.inp check c3d10.inp
expect_error "no *NODE section" nonodes.inp check nonodes.inp
expect_error "node tag 1 appears twice" dupnode.inp check dupnode.inp
expect_error "*INCLUDE is not supported" include.inp check include.inp
expect_error "material 99999 is not a material label" badset.inp check badset.inp
expect_error "both tetrahedra and hexahedra" mixed.inp check mixed.inp
: > empty.vtu
expect_error "empty file" empty.vtu check empty.vtu
expect_error "no such file" missing.msh check missing.msh
mkdir -p dir.mesh
expect_error "is a directory" dir.mesh check dir.mesh

# --- volume headers that claim more than the file or the machine holds -------------------------------
# A gzip NIfTI whose header claims 2048x2048x1024 float32 (16 GiB) over 20 MB of data: refused as
# truncated with memory that grew with the data, never the 16 GiB the header asks for.
"$PY" - <<'PY' || fail "cannot make big.nii.gz"
import gzip, os, struct
h = bytearray(348)
struct.pack_into("<i", h, 0, 348)
struct.pack_into("<8h", h, 40, 3, 2048, 2048, 1024, 1, 1, 1, 1)
struct.pack_into("<hh", h, 70, 16, 32)          # float32
struct.pack_into("<8f", h, 76, 1, 1, 1, 1, 1, 1, 1, 1)
struct.pack_into("<f", h, 108, 352.0)
h[344:348] = b"n+1\0"
with gzip.open("big.nii.gz", "wb", compresslevel=1) as f:
    f.write(bytes(h) + bytes(4) + os.urandom(20 << 20))
PY
"$PY" - "$HEWMESH" <<'PY' || fail "big.nii.gz: $(cat err.txt)"
import resource, subprocess, sys
r = subprocess.run([sys.argv[1], "info", "big.nii.gz"], capture_output=True, text=True)
open("err.txt", "w").write(r.stderr)
peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
assert r.returncode == 2 and "truncated" in r.stderr and r.stderr.count("\n") == 1, (r.returncode, r.stderr)
# Under ASan (tests/sanitize/run_asan.sh sets HEWMESH_SANITIZED) the reserved address space gets shadow
# memory (1/8 of it, touched), so the resident size no longer measures what the reader allocated.
import os
if not os.environ.get("HEWMESH_SANITIZED"):
    assert peak_mb < 400, "peak memory %.0f MB for 20 MB of data" % peak_mb
PY
# An uncompressed header claiming 1 TiB of uint8 on a sparse file of that size: refused by memory (4 TiB of
# floats), before anything is allocated.
"$PY" - <<'PY' && expect_error "needs 4.0 TiB for 32767x32767x1024 float32 voxels, the machine has" huge.nii info huge.nii
import struct
h = bytearray(352)
struct.pack_into("<i", h, 0, 348)
struct.pack_into("<8h", h, 40, 3, 32767, 32767, 1024, 1, 1, 1, 1)
struct.pack_into("<hh", h, 70, 2, 8)            # uint8
struct.pack_into("<8f", h, 76, 1, 1, 1, 1, 1, 1, 1, 1)
struct.pack_into("<f", h, 108, 352.0)
h[344:348] = b"n+1\0"
with open("huge.nii", "wb") as f:
    f.write(h)
    f.truncate(352 + 32767 * 32767 * 1024)
PY
rm -f huge.nii

# --- convert keeps every voxel type and value exactly ---------------------------------------------------
if "$PY" -c "import nibabel, numpy" 2> /dev/null; then
  "$PY" - <<'PY' || fail "cannot make the exact-value volumes"
import nibabel as nib, numpy as np
vals = {"uint32": [16777217, 4294967295, 0, 1], "int32": [-2147483648, 2147483647, -1, 16777217],
        "float64": [0.1 + 0.2, 1e-300, -1.7976931348623157e308, 1 / 3], "uint16": [65535, 0, 1, 65534],
        "int8": [-128, 127, 0, -1]}
for t, v in vals.items():
    img = nib.Nifti1Image(np.array(v, dtype=t).reshape(2, 2, 1), np.diag([0.5, 0.7, 1.1, 1]))
    img.header.set_data_dtype(t)
    nib.save(img, "exact_%s.nii" % t)
PY
  for t in uint32 int32 float64 uint16 int8; do
    prev=exact_$t.nii
    for out in a.nrrd b.mha c.nhdr d.mhd e.nii.gz f.nii; do
      "$HEWMESH" -q convert $prev ${t}_$out 2> err.txt || { fail "convert $prev -> ${t}_$out: $(cat err.txt)"; break; }
      prev=${t}_$out
    done
    "$PY" - exact_$t.nii ${t}_f.nii <<'PY' || fail "$t values or type changed through NRRD, MetaImage and NIfTI"
import sys, nibabel as nib, numpy as np
a, b = nib.load(sys.argv[1]), nib.load(sys.argv[2])
assert a.get_data_dtype() == b.get_data_dtype(), (a.get_data_dtype(), b.get_data_dtype())
x, y = np.asanyarray(a.dataobj), np.asanyarray(b.dataobj)
assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), (x.ravel(), y.ravel())
assert np.allclose(a.affine, b.affine)
PY
  done
  expect_error "do not fit the requested type uint8" out8.nii convert exact_uint16.nii out8.nii --output-type uint8
  [ -e out8.nii ] && fail "a refused convert left out8.nii"
  "$HEWMESH" -q convert exact_uint16.nii out32.nii --output-type int32 2> err.txt || fail "--output-type int32: $(cat err.txt)"
  "$PY" -c "import nibabel as nib; i = nib.load('out32.nii'); assert str(i.get_data_dtype()) == 'int32', i.get_data_dtype(); assert int(i.dataobj[0,0,0]) == 65535" \
    || fail "--output-type int32 did not store int32"
  expect_error "--output-type 'int12'" int12 convert exact_uint16.nii o.nii --output-type int12

  # --- evaluate with labels up to 65535 needs memory for the labels present only -----------------------
  "$PY" - <<'PY' || fail "cannot make the label volumes"
import nibabel as nib, numpy as np
seg = np.zeros((8, 8, 8), np.uint16); seg[2:6, 2:6, 2:6] = 65535; seg[0, 0, 0] = 300
truth = seg.copy(); truth[0, 0, 0] = 0
for name, v in (("seg65535.nii", seg), ("truth65535.nii", truth)):
    nib.save(nib.Nifti1Image(v, np.eye(4)), name)
PY
  "$PY" - "$HEWMESH" <<'PY' || fail "evaluate with label 65535: $(cat err.txt)"
import json, resource, subprocess, sys
r = subprocess.run([sys.argv[1], "evaluate", "seg65535.nii", "--truth", "truth65535.nii", "--json"], capture_output=True, text=True)
open("err.txt", "w").write(r.stderr)
assert r.returncode == 0, r.stderr
j = json.loads(r.stdout)
assert j["labels"] == [0, 300, 65535], j["labels"]
assert len(j["confusion"]) == 3 and j["confusion"][0][1] == 1, j["confusion"]
assert resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss < 200 * 1024
PY
fi

ls -a | grep -q "hewmesh-tmp" && fail "temporaries left behind: $(ls -a | grep hewmesh-tmp)"
[ $failures -eq 0 ] && echo "all bad-file checks passed"
[ $failures -eq 0 ]
