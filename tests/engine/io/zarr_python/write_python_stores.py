"""python3-zarr writes the stores hewmesh must read: every dtype and compressor (blosc with every inner
codec and shuffle), both chunk-key separators, C and F order, ragged edge chunks, arrays with missing
chunks (fill_value), and an OME-NGFF 0.4 image with a second level in micrometres and a label image.
Each array's expected values go beside it as raw little-endian float64 (x fastest). Writes
DIR/manifest.json. Usage: write_python_stores.py DIR"""
import json
import os
import sys

import numcodecs
import numpy as np
import zarr
from numcodecs import Blosc

out = sys.argv[1]
rng = np.random.default_rng(7)
dtypes = ["|u1", "|i1", "<u2", ">u2", "<i2", ">i2", "<u4", "<i4", "<f4", ">f4", "<f8"]
compressors = [None, numcodecs.Zlib(level=1), numcodecs.GZip(level=5), numcodecs.Zstd(level=3),
               Blosc("lz4", 5, Blosc.SHUFFLE), Blosc("zstd", 3, Blosc.BITSHUFFLE), Blosc("lz4hc", 4, Blosc.NOSHUFFLE),
               Blosc("blosclz", 5, Blosc.AUTOSHUFFLE), Blosc("zlib", 2, Blosc.SHUFFLE)]
shape, chunks = (11, 13, 17), (4, 5, 6)
manifest = []


def values(dt, shape):
    d = np.dtype(dt)
    if d.kind == "f":
        return (rng.standard_normal(shape) * 1000).astype(np.float32).astype(d)  # float32-exact
    info = np.iinfo(d)
    lo, hi = max(int(info.min), -(1 << 24)), min(int(info.max), 1 << 24)  # float32-exact
    a = rng.integers(lo, hi, size=shape, endpoint=True).astype(d)
    a.flat[0], a.flat[1] = lo, hi
    return a


def add(path, expect, **meta):
    np.asarray(expect, dtype="<f8").tofile(path + ".expect")
    manifest.append(dict(store=path, expect=path + ".expect", shape=list(expect.shape), **meta))


i = 0
for dt in dtypes:
    for c in compressors:
        sep = "./"[i % 2]
        order = "CF"[(i // 2) % 2]
        i += 1
        path = os.path.join(out, f"a{i:03d}.zarr")
        z = zarr.open_array(path, mode="w", shape=shape, chunks=chunks, dtype=dt, compressor=c, order=order,
                            dimension_separator=sep, fill_value=0)
        a = values(dt, shape)
        z[:] = a
        add(path, a, dtype=dt, order=order, separator=sep, compressor=None if c is None else c.get_config())

# Missing chunks read as fill_value: only a box is written, and chunks equal to the fill are not stored.
for dt, fill in [("<u2", 7), ("<f4", float("nan")), ("|i1", -3)]:
    for sep in "./":
        i += 1
        path = os.path.join(out, f"a{i:03d}.zarr")
        z = zarr.open_array(path, mode="w", shape=shape, chunks=chunks, dtype=dt, fill_value=fill,
                            dimension_separator=sep, write_empty_chunks=False)
        a = np.full(shape, fill, dtype=dt)
        box = (slice(2, 7), slice(3, 9), slice(0, 5))
        a[box] = values(dt, a[box].shape)
        z[box] = a[box]
        add(path, a, dtype=dt, order="C", separator=sep, compressor=z.compressor.get_config(), missing=True)

# An OME-NGFF 0.4 image (c, z, y, x; micrometre) with two levels and a label image.
img = os.path.join(out, "image.zarr")
root = zarr.open_group(img, mode="w")
a0 = values("<u2", (2, 9, 10, 11))
a1 = a0[:, ::2, ::2, ::2]
for k, a in enumerate([a0, a1]):
    z = root.create_dataset(str(k), shape=a.shape, chunks=(1, 4, 4, 4), dtype=a.dtype, dimension_separator="/")
    z[:] = a
ct = lambda f: [{"type": "scale", "scale": [1, 2.0 * f, 0.5 * f, 0.25 * f]},
                {"type": "translation", "translation": [0, 10.0, 20.0, 30.0]}]
root.attrs["multiscales"] = [{"version": "0.4", "name": "image",
                              "axes": [{"name": "c", "type": "channel"}] +
                                      [{"name": n, "type": "space", "unit": "micrometer"} for n in "zyx"],
                              "datasets": [{"path": "0", "coordinateTransformations": ct(1)},
                                           {"path": "1", "coordinateTransformations": ct(2)}]}]
labels = root.create_group("labels")
labels.attrs["labels"] = ["cells"]
cells = labels.create_group("cells")
lab = (a0[0] % 4).astype("|u1")
z = cells.create_dataset("0", shape=lab.shape, chunks=(4, 4, 4), dtype=lab.dtype, dimension_separator="/")
z[:] = lab
cells.attrs["multiscales"] = [{"version": "0.4", "axes": [{"name": n, "type": "space", "unit": "micrometer"} for n in "zyx"],
                               "datasets": [{"path": "0", "coordinateTransformations": [{"type": "scale", "scale": [2.0, 0.5, 0.25]}]}]}]
cells.attrs["image-label"] = {"version": "0.4", "colors": [{"label-value": 1, "rgba": [255, 0, 0, 255]}]}
np.asarray(a0[1], dtype="<f8").tofile(img + ".expect1")
np.asarray(a1[1], dtype="<f8").tofile(img + ".level1")
np.asarray(lab, dtype="<f8").tofile(img + ".labels")
json.dump(manifest, open(os.path.join(out, "manifest.json"), "w"), indent=1)
print(f"wrote {len(manifest)} arrays and image.zarr")
