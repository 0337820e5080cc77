#!/usr/bin/python3
"""Label identity check for changes that must not move a single voxel (issue 23's memory work).

Runs `hewmesh segment --device cpu` with a reference binary and a candidate binary on the same volumes
and options, and compares the label images voxel for voxel after decompression (nibabel, np.array_equal).
The reference outputs are cached in --out/<name>.base.nii.gz and reused when present (delete them after
rebuilding the reference binary).

    tools/bench/check_label_identity.py --base build_base/hewmesh --new build/bin/hewmesh --out /tmp/ident

Exit status 0 when every pair is identical, 1 otherwise.
"""
import argparse
import glob
import os
import subprocess
import sys

import nibabel as nib
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SHARED = os.path.join(os.path.dirname(ROOT), "shared", "data")


def volumes():
    v = sorted(glob.glob(os.path.join(SHARED, "brainweb_sim", "*.nii.gz")))
    v.append(os.path.join(SHARED, "nii2mesh", "bet.nii.gz"))
    v.append("/usr/share/mricron/templates/ch2bet.nii.gz")
    return [p for p in v if os.path.exists(p)]


# (tag, extra options): the defaults on every volume; a few variants on the first one, so that the
# other ring-count widths (ω = 3: uint8 up to 122 neighbours; ω = 4: uint16) and methods are covered.
DEFAULT = [("default", [])]
VARIANTS = [
    ("omega3", ["--omega", "3"]),
    ("omega4", ["--omega", "4", "--max-iter", "6"]),
    ("ewcvt", ["--method", "ewcvt"]),
    ("kmeans", ["--method", "kmeans"]),
    ("bias_off", ["--bias", "off", "--pv-volumes", "off"]),
]


def run(binary, src, opts, out):
    subprocess.run([binary, "-q", "--device", "cpu", "segment", src, "-o", out, *opts], check=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--base", required=True)
    ap.add_argument("--new", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--no-variants", action="store_true")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    vols = volumes()
    cases = [(v, t, o) for v in vols for t, o in DEFAULT]
    if not a.no_variants and vols:
        cases += [(vols[0], t, o) for t, o in VARIANTS]
    bad = 0
    for src, tag, opts in cases:
        name = os.path.basename(src).replace(".nii.gz", "") + "." + tag
        base = os.path.join(a.out, name + ".base.nii.gz")
        new = os.path.join(a.out, name + ".new.nii.gz")
        if not os.path.exists(base):
            run(a.base, src, opts, base)
        run(a.new, src, opts, new)
        x = np.asanyarray(nib.load(base).dataobj)
        y = np.asanyarray(nib.load(new).dataobj)
        same = x.shape == y.shape and x.dtype == y.dtype and np.array_equal(x, y)
        diff = "" if same or x.shape != y.shape else f" ({int(np.count_nonzero(x != y))} voxels differ)"
        print(f"{'identical' if same else 'DIFFERENT'}  {name}  {x.shape} {x.dtype}{diff}", flush=True)
        bad += not same
    print(f"{len(cases) - bad} of {len(cases)} identical")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
