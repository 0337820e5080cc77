"""python3-zarr reads the OME-Zarr stores hewmesh wrote: values, chunks, compressor, separator, dtype,
multiscales metadata, pyramid levels (2x2x2 mean / mode recomputed here) and labels metadata.
Usage: check_hewmesh_stores.py MANIFEST.json  (written by test_zarr_python.cpp). Prints one line per
failure and exits 1 if any."""
import json
import os
import sys

import numpy as np
import zarr

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
    return cond


def blocks(a, fill):
    """The 2x2x2 blocks of a (z,y,x) array as (Z,Y,X,8), padded at odd edges with `fill`."""
    pad = [(0, s % 2) for s in a.shape]
    p = np.pad(a, pad, constant_values=fill)
    z, y, x = (s // 2 for s in p.shape)
    return p.reshape(z, 2, y, 2, x, 2).transpose(0, 2, 4, 1, 3, 5).reshape(z, y, x, 8)


def mean_level(a, integer):
    b = blocks(a.astype(np.float64), np.nan)
    m = np.nanmean(b, axis=3)
    return np.rint(m) if integer else m.astype(np.float32)


def mode_level(a):
    b = blocks(a.astype(np.int64), -1)
    out = np.zeros(b.shape[:3], dtype=np.int64)
    for idx in np.ndindex(*b.shape[:3]):
        v = b[idx]
        v = v[v >= 0]
        vals, counts = np.unique(v, return_counts=True)  # sorted values: argmax takes the smaller on ties
        out[idx] = vals[np.argmax(counts)]
    return out


def check_multiscales(name, attrs, e, prefix):
    ms = attrs["multiscales"][0]
    check(ms["version"] == "0.4", f"{name}: multiscales version {ms['version']}")
    check([a["name"] for a in ms["axes"]] == ["z", "y", "x"], f"{name}: axes {ms['axes']}")
    check(all(a["type"] == "space" and a["unit"] == "millimeter" for a in ms["axes"]), f"{name}: axis types/units")
    check(len(ms["datasets"]) == e["levels"], f"{name}: {len(ms['datasets'])} datasets, expected {e['levels']}")
    sp = np.array(e["spacing"][::-1])  # z, y, x
    org = np.array(e["origin"][::-1])
    for k, d in enumerate(ms["datasets"]):
        check(d["path"] == f"{prefix}{k}", f"{name}: dataset path {d['path']}")
        t = {x["type"]: x for x in d["coordinateTransformations"]}
        check(np.allclose(t["scale"]["scale"], sp * 2**k), f"{name}: level {k} scale {t['scale']['scale']}")
        check(np.allclose(t["translation"]["translation"], org + 0.5 * (2**k - 1) * sp),
              f"{name}: level {k} translation {t['translation']['translation']}")


def check_array(name, arr, e, expect):
    z = arr
    check(z.dtype == np.dtype(e["dtype"]), f"{name}: dtype {z.dtype}, expected {e['dtype']}")
    check(list(z.chunks) == [min(c, s) for c, s in zip(e["chunks"][::-1], z.shape)], f"{name}: chunks {z.chunks}")
    cfg = None if z.compressor is None else z.compressor.get_config()
    check(cfg == e["compressor"], f"{name}: compressor {cfg}, expected {e['compressor']}")
    check(z._dimension_separator == e["separator"], f"{name}: separator {z._dimension_separator}")
    data = z[:]
    check(data.shape == expect.shape, f"{name}: shape {data.shape}, expected {expect.shape}")
    if data.shape == expect.shape:
        bad = np.count_nonzero(data.astype(np.float64) != expect.astype(np.float64))
        check(bad == 0, f"{name}: {bad} of {data.size} voxels differ")


def check_image(e):
    g = zarr.open_group(e["store"], mode="r")
    name = os.path.basename(e["store"])
    check_multiscales(name, dict(g.attrs), e, "")
    shape = tuple(e["dims"][::-1])
    level = np.fromfile(e["expect"], dtype="<f4").reshape(shape)
    integer = np.dtype(e["dtype"]).kind in "iu"
    for k in range(e["levels"]):
        check_array(f"{name}/{k}", g[str(k)], e, level)
        level = mean_level(level, integer)


def check_labels(e):
    g = zarr.open_group(e["store"], mode="r")
    name = os.path.basename(e["store"])
    check(g["labels"].attrs["labels"] == ["segmentation"], f"{name}: labels/.zattrs {dict(g['labels'].attrs)}")
    check_multiscales(name, dict(g.attrs), e, "labels/segmentation/")
    lg = g["labels/segmentation"]
    la = dict(lg.attrs)
    check_multiscales(name + "/labels/segmentation", la, e, "")
    il = la.get("image-label", {})
    check(il.get("version") == "0.4", f"{name}: image-label {il}")
    level = np.fromfile(e["expect"], dtype="<u2").reshape(tuple(e["dims"][::-1]))
    values = sorted(int(v) for v in np.unique(level))[:256]  # hewmesh lists at most 256 colours
    listed = [c["label-value"] for c in il.get("colors", [])]
    check(listed == values, f"{name}: colours for {listed[:5]}..., expected {values[:5]}... ({len(values)} values)")
    check(all(len(c["rgba"]) == 4 for c in il.get("colors", [])), f"{name}: rgba")
    for k in range(e["levels"]):
        check_array(f"{name}/labels/segmentation/{k}", lg[str(k)], e, level)
        level = mode_level(level)


manifest = json.load(open(sys.argv[1]))
for e in manifest:
    try:
        (check_image if e["kind"] == "image" else check_labels)(e)
    except Exception as ex:  # a store python3-zarr cannot open is a failure, not a crash
        failures.append(f"{e['store']}: {type(ex).__name__}: {ex}")
for f in failures:
    print("FAIL:", f)
print(f"checked {len(manifest)} stores, {len(failures)} failures")
sys.exit(1 if failures else 0)
