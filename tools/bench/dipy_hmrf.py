#!/usr/bin/python3
"""dipy's HMRF tissue classifier (Debian python3-dipy) as a segmentation peer for tools/bench/segmentation.

  tools/bench/dipy_hmrf.py IN.nii.gz OUT.nii.gz [--classes 3] [--beta 0.3] [--tissues T]

Classifies every voxel into --classes classes (default 3, CSF/GM/WM, the zero background going with the
darkest, which is the setting that reproduces the issue's 91.5% on the real 3 mm T1; --classes 4
--tissues 3 gives the background its own class and measured 89.1% there), then writes 0 outside the brain
(intensity 0) and the tissue classes 1.. sorted by mean intensity inside, so `hewmesh evaluate` scores
it like hewmesh's own output. Prints one
JSON line: seconds (the classification alone), classes, beta.
"""
import argparse
import json
import time

import nibabel as nib
import numpy as np
from dipy.segment.tissue import TissueClassifierHMRF


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("input")
    ap.add_argument("output")
    ap.add_argument("--classes", type=int, default=3)
    ap.add_argument("--beta", type=float, default=0.3)
    ap.add_argument("--tissues", type=int, default=0,
                    help="how many of the classes are tissues (default: all; with --classes 4 and --tissues 3 one class is the background)")
    a = ap.parse_args()
    img = nib.load(a.input)
    data = np.asarray(img.get_fdata(), dtype=np.float64)
    t0 = time.monotonic()
    _, seg, _ = TissueClassifierHMRF(verbose=False).classify(data, a.classes, a.beta)
    seconds = time.monotonic() - t0
    seg = np.asarray(seg).astype(np.int64)
    # The tissue classes are the classes - 1 most populous labels inside the brain (intensity > 0; the
    # remaining class holds the zero background), numbered 1.. by mean intensity; any other label found
    # inside goes to the tissue class of the nearest mean.
    brain = data > 0
    labels, counts = np.unique(seg[brain], return_counts=True)
    means = {int(c): float(data[brain & (seg == c)].mean()) for c in labels}
    tissues = sorted([int(c) for c in labels[np.argsort(-counts)][: a.tissues or a.classes]], key=lambda c: means[c])
    out = np.zeros(seg.shape, np.uint8)
    for c in labels:
        c = int(c)
        rank = min(range(len(tissues)), key=lambda k: abs(means[tissues[k]] - means[c]))
        out[brain & (seg == c)] = rank + 1
    nib.save(nib.Nifti1Image(out, img.affine), a.output)
    print(json.dumps({"seconds": seconds, "classes": a.classes, "beta": a.beta}))


if __name__ == "__main__":
    main()
