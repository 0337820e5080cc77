#!/usr/bin/env bash
set -uo pipefail
# A full disk (ENOSPC on a small tmpfs, when mount is permitted) and a file-size limit (EFBIG under
# `ulimit -f` with SIGXFSZ ignored, always): the command ends with exit 2 and one error line that names
# the file and says "disk full" / "file too large", leaves no temporary, and the files that were at its
# output paths before are intact (a mesh and its report, a detached .nhdr/.raw.gz pair, labels).
source "$(dirname "$0")/lib.sh"
needs_python numpy nibabel

"$py" - <<'PY'
import numpy as np, nibabel as nib
n = 40; z, y, x = np.mgrid[0:n, 0:n, 0:n]
r = np.sqrt((x - 19.5) ** 2 + (y - 19.5) ** 2 + (z - 19.5) ** 2)
lab = np.where(r < 8, 2, np.where(r < 15, 1, 0)).astype(np.uint16)
nib.save(nib.Nifti1Image(lab.transpose(2, 1, 0), np.eye(4)), "labels.nii.gz")
img = np.random.default_rng(2).normal(100, 20, (96, 96, 96)).astype(np.float32)
nib.save(nib.Nifti1Image(img, np.eye(4)), "image.nii")
PY

failures=0
bad() { echo "FAIL [$case_name]: $*"; failures=$((failures + 1)); }

# expect_refused NAME DIR WORDS FILES -- COMMAND...: (with fill_dir set, that folder is filled up first) the command (run by run_limited) must exit 2 with one
# stderr line containing WORDS and naming a file in DIR; no temporary in DIR; each of FILES (comma list,
# in DIR) still holds "previous <name>".
expect_refused() {
  case_name=$1; local dir=$2 words=$3 files=$4; shift 5
  local f rc=0
  IFS=, read -ra names <<< "$files"
  [[ -n ${fill_dir:-} ]] && rm -f "$fill_dir/fill"
  for f in "${names[@]}"; do echo "previous $f" > "$dir/$f" || { bad "cannot prepare $dir/$f"; return; }; done
  if [[ -n ${fill_dir:-} ]]; then  # the rest of the small file system taken
    dd if=/dev/zero of="$fill_dir/fill" bs=4k 2> /dev/null
  fi
  "$@" 2> err.log > /dev/null || rc=$?
  echo "$case_name: exit $rc: $(head -c 300 err.log)"
  [[ $rc == 2 ]] || bad "exit $rc, expected 2"
  [[ $(wc -l < err.log) == 1 ]] || { bad "expected one error line, got:"; cat err.log; }
  grep -q "$words" err.log || bad "no '$words' in the message"
  grep -q "$dir/" err.log || bad "the message names no file in $dir"
  local left; left=$(find "$dir" -name '*hewmesh-tmp*' | head -3)
  [[ -z $left ]] || bad "temporaries left: $left"
  for f in "${names[@]}"; do
    [[ $(cat "$dir/$f" 2> /dev/null) == "previous $f" ]] || bad "the previous $f was replaced or lost"
  done
}

# The file-size limit: 32 KiB, SIGXFSZ ignored so that a write past it fails with EFBIG.
limited() { ( trap '' XFSZ; ulimit -f 32; exec "$@" ); }
mkdir -p lim
expect_refused mesh-efbig "$work/lim" "file too large" m.vtu,m.json -- limited "$hewmesh" -q mesh labels.nii.gz -o "$work/lim/m.vtu" --report "$work/lim/m.json"
expect_refused pair-efbig "$work/lim" "file too large" c.nhdr,c.raw.gz -- limited "$hewmesh" -q convert image.nii "$work/lim/c.nhdr"
expect_refused labels-efbig "$work/lim" "file too large" s.nii,s.json -- limited "$hewmesh" -q segment image.nii -o "$work/lim/s.nii" --classes 3 --max-iter 2 --report "$work/lim/s.json"

# A full disk: a 1 MiB tmpfs, filled up after the previous files are in place (root only; skipped where
# mount is not permitted).
mkdir -p full
if mount -t tmpfs -o size=1m tmpfs "$work/full" 2> /dev/null; then
  trap 'umount "$work/full"' EXIT
  fill_dir=$work/full
  expect_refused mesh-enospc "$work/full" "disk full" m.vtu,m.json -- "$hewmesh" -q mesh labels.nii.gz -o "$work/full/m.vtu" --report "$work/full/m.json"
  expect_refused pair-enospc "$work/full" "disk full" c.nhdr,c.raw.gz -- "$hewmesh" -q convert image.nii "$work/full/c.nhdr"
else
  echo "mount of a tmpfs is not permitted here: the ENOSPC half is skipped (the EFBIG half ran)"
fi

[[ $failures == 0 ]] || { echo "$failures case(s) failed"; exit 1; }
echo OK
