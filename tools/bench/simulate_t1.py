#!/usr/bin/python3
"""T1-like test volumes for the segmentation benchmark (tools/bench/segmentation), made so that a default
tuned on the shared simulations can be caught on other noise levels, fields and seeds.

  simulate_t1.py phantom OUT.nii.gz [--noise 5] [--field 20] [--field-model random|poly|coil|none] [--seed 1]
                 [--gm-regional 0] [--phantom PATH] [--blur 0.9]
  simulate_t1.py field IN.nii.gz OUT.nii.gz [--field 40] [--field-model random|poly|coil] [--seed 1]

`phantom`: the recipe of ../shared/data/brainweb_sim (its README): each label of the BrainWeb crisp phantom
gets the mean T1 intensity measured on the real BrainWeb 3 mm T1 (bg 0, CSF 45, GM 105, WM 145, fat 198,
muscle 88, skin 48, skull 12, glial 105, connective 135), a Gaussian blur of --blur voxels stands in for
partial volume, then a multiplicative field spanning 1 +- field/2 % over the head, then Rician noise of
sigma noise % of the WM mean. The field models (all drawn from --seed):
  random  low-pass filtered white noise (Gaussian, 30 voxels), a smooth field that is no polynomial;
  poly    a random polynomial of total degree 3 in the scaled coordinates;
  coil    a receive-coil-like fall-off exp(-d / 60 voxels) from a random point outside the head;
  none    b = 1.
--gm-regional G (anatomy, not a field): grey matter (labels 2 and 8) alone is multiplied by 1 + G/100 * t(x)
with t a smooth random function in [-1, 1] (another draw than the field's), before the blur.
`field`: multiplies a real scan (any NIfTI) by a smooth field of the same models over its non-zero voxels;
the output keeps the input's header and data type (clipped to its range).
Prints one JSON line: the field's range over the head and the noise sigma. Needs /usr/bin/python3 with numpy,
scipy and nibabel (Debian python3-scipy, python3-nibabel).
"""
import argparse
import gzip
import json
import os

import nibabel as nib
import numpy as np
from scipy import ndimage

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "..", "..", "..", "shared", "data")
MEANS = {0: 0, 1: 45, 2: 105, 3: 145, 4: 198, 5: 88, 6: 48, 7: 12, 8: 105, 9: 135}
WM_MEAN = 145.0


def read_phantom(path):
    with gzip.open(path, "rb") as f:
        a = np.frombuffer(f.read(), dtype=np.uint8)
    return a.reshape(181, 217, 181).transpose(2, 1, 0)  # [x, y, z]


def smooth_random(shape, rng, sigma=30.0):
    """A smooth random function scaled to [-1, 1] over the whole grid."""
    t = ndimage.gaussian_filter(rng.standard_normal(shape), sigma, mode="wrap")
    t -= t.min()
    return 2.0 * t / max(t.max(), 1e-12) - 1.0


def field_shape(shape, model, rng):
    """A smooth function t(x) of the given model (not yet scaled), [x, y, z] order."""
    if model == "random":
        return smooth_random(shape, rng)
    axes = [np.linspace(-1, 1, n) for n in shape]
    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    if model == "poly":
        t = np.zeros(shape)
        for a in range(4):
            for b in range(4 - a):
                for c in range(4 - a - b):
                    if a + b + c:
                        t += rng.standard_normal() * X ** a * Y ** b * Z ** c
        return t
    if model == "coil":
        d = rng.standard_normal(3)
        p = 1.3 * d / np.linalg.norm(d)  # a point just outside the unit cube's inscribed sphere
        dist = np.sqrt(((X - p[0]) * shape[0] / 2) ** 2 + ((Y - p[1]) * shape[1] / 2) ** 2 + ((Z - p[2]) * shape[2] / 2) ** 2)
        return np.exp(-dist / 60.0)
    raise SystemExit("unknown field model " + model)


def scaled_field(shape, head, model, percent, rng):
    """b(x) spanning 1 +- percent/2 % over the head voxels (b = 1 for percent 0 or model none)."""
    if model == "none" or percent <= 0:
        return np.ones(shape)
    t = field_shape(shape, model, rng)
    lo, hi = t[head].min(), t[head].max()
    u = 2.0 * (t - lo) / max(hi - lo, 1e-12) - 1.0
    return 1.0 + percent / 200.0 * u


def phantom_command(a):
    rng = np.random.default_rng(a.seed)
    ph = read_phantom(a.phantom)
    img = np.zeros(ph.shape)
    for label, mean in MEANS.items():
        img[ph == label] = mean
    if a.gm_regional:
        t = smooth_random(ph.shape, np.random.default_rng(a.seed + 1000))
        gm = np.isin(ph, [2, 8])
        img[gm] *= 1.0 + a.gm_regional / 100.0 * t[gm]
    if a.blur > 0:
        img = ndimage.gaussian_filter(img, a.blur)
    head = ph > 0
    b = scaled_field(ph.shape, head, a.field_model, a.field, rng)
    img *= b
    sigma = a.noise / 100.0 * WM_MEAN
    if sigma > 0:
        img = np.sqrt((img + rng.normal(0, sigma, img.shape)) ** 2 + rng.normal(0, sigma, img.shape) ** 2)
    out = nib.Nifti1Image(np.clip(np.rint(img), 0, 255).astype(np.uint8), np.eye(4))
    out.header.set_xyzt_units("mm")
    nib.save(out, a.output)
    print(json.dumps(dict(output=a.output, field=[float(b[head].min()), float(b[head].max())], sigma=sigma,
                          model=a.field_model, seed=a.seed, gm_regional=a.gm_regional)))


def field_command(a):
    rng = np.random.default_rng(a.seed)
    im = nib.load(a.input)
    data = np.asarray(im.dataobj)
    head = data > 0
    b = scaled_field(data.shape, head, a.field_model, a.field, rng)
    info = np.iinfo(data.dtype) if np.issubdtype(data.dtype, np.integer) else None
    out = data * b
    if info:
        out = np.clip(np.rint(out), info.min, info.max)
    nib.save(nib.Nifti1Image(out.astype(data.dtype), im.affine, im.header), a.output)
    print(json.dumps(dict(output=a.output, field=[float(b[head].min()), float(b[head].max())], model=a.field_model,
                          seed=a.seed)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("phantom", help="a T1-like volume from the crisp phantom")
    p.add_argument("output")
    p.add_argument("--phantom", default=os.path.join(DATA, "brainweb", "phantom_1.0mm_normal_crisp.rawb.gz"))
    p.add_argument("--noise", type=float, default=5.0, help="Rician sigma, %% of the WM mean")
    p.add_argument("--field", type=float, default=20.0, help="field spans 1 +- field/2 %%")
    p.add_argument("--field-model", default="random", choices=["random", "poly", "coil", "none"])
    p.add_argument("--gm-regional", type=float, default=0.0, help="GM alone varies by +- this %% (anatomy)")
    p.add_argument("--blur", type=float, default=0.9, help="Gaussian blur in voxels (partial volume)")
    p.add_argument("--seed", type=int, default=1)
    f = sub.add_parser("field", help="a real scan times a smooth field")
    f.add_argument("input")
    f.add_argument("output")
    f.add_argument("--field", type=float, default=40.0)
    f.add_argument("--field-model", default="random", choices=["random", "poly", "coil"])
    f.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    phantom_command(a) if a.cmd == "phantom" else field_command(a)


if __name__ == "__main__":
    main()
