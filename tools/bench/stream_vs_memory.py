#!/usr/bin/env python3
"""How a streamed segmentation differs from the in-memory one, on the shared BrainWeb-like simulations
upsampled (issue 23: "say how the streamed result differs from the full in-memory one and by how much").

For each configuration: the 1 mm simulation, brain voxels only (crisp phantom labels 1, 2, 3, 8; others set
to 0, the segmentation benchmark's protocol), is upsampled by --factor along each axis (each voxel repeated,
plus Gaussian noise of --noise grey levels so that the copies are not identical), written as an OME-Zarr
store (hewmesh convert), and segmented twice with the default options:

    hewmesh --device cpu segment IMAGE.zarr -o mem.zarr --report mem.json                  # in memory
    hewmesh --device cpu segment IMAGE.zarr -o str.zarr --stream --memory-limit M --report str.json

Printed per configuration (one JSON line, then a Markdown table row): voxels, seconds and peak RSS of
each run (/usr/bin/time), the fraction of voxels on which the two label images agree, SA of each against
the upsampled phantom over brain voxels (CSF = 1, GM = 2 + 8, WM = 3), and each class's volume error
against the phantom's (%).

Usage: tools/bench/stream_vs_memory.py --hewmesh build/bin/hewmesh [--data ../shared/data]
       [--configs pn3_rf20,pn9_rf40] [--factor 2] [--noise 2] [--memory-limit 2G] [--work DIR]
"""
import argparse
import gzip
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
import nibabel as nib
import zarr


def read_raw_gz(path, shape_xyz):
    with gzip.open(path, "rb") as f:
        a = np.frombuffer(f.read(), dtype=np.uint8)
    nx, ny, nz = shape_xyz
    return a.reshape(nz, ny, nx).transpose(2, 1, 0)


def timed(cmd):
    """Runs cmd under /usr/bin/time -v: (seconds, peak RSS bytes)."""
    r = subprocess.run(["/usr/bin/time", "-v"] + cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.exit("failed: %s\n%s" % (" ".join(cmd), r.stderr[-2000:]))
    secs = rss = None
    for line in r.stderr.splitlines():
        line = line.strip()
        if line.startswith("Elapsed (wall clock) time"):
            t = line.split(": ", 1)[1].split(":")
            secs = sum(float(x) * 60 ** i for i, x in enumerate(reversed(t)))
        if line.startswith("Maximum resident set size"):
            rss = int(line.split(": ")[1]) * 1024
    return secs, rss


def labels_xyz(store):
    return zarr.open(store, mode="r")["labels/segmentation/0"][:].transpose(2, 1, 0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--hewmesh", required=True)
    ap.add_argument("--data", default=os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "data"))
    ap.add_argument("--configs", default="pn3_rf20,pn9_rf40")
    ap.add_argument("--factor", type=int, default=2)
    ap.add_argument("--noise", type=float, default=2.0, help="Gaussian noise added after upsampling, grey levels")
    ap.add_argument("--memory-limit", default="2G")
    ap.add_argument("--work", default=None)
    a = ap.parse_args()
    if not os.path.isdir(os.path.join(a.data, "brainweb")):
        sys.exit("no shared data at %s" % a.data)
    work = a.work or tempfile.mkdtemp(prefix="hewmesh-stream-")
    os.makedirs(work, exist_ok=True)
    ph = read_raw_gz(os.path.join(a.data, "brainweb", "phantom_1.0mm_normal_crisp.rawb.gz"), (181, 217, 181))
    brain = np.isin(ph, [1, 2, 3, 8])
    truth = np.select([ph == 1, np.isin(ph, [2, 8]), ph == 3], [1, 2, 3], 0).astype(np.uint8)
    f = a.factor
    truth_up = truth.repeat(f, 0).repeat(f, 1).repeat(f, 2)
    brain_up = truth_up > 0
    rows = []
    for name in a.configs.split(","):
        img = np.asarray(nib.load(os.path.join(a.data, "brainweb_sim", "sim_t1_1mm_%s.nii.gz" % name)).dataobj)
        img = np.where(brain, img, 0).astype(np.float32)
        up = img.repeat(f, 0).repeat(f, 1).repeat(f, 2)
        rng = np.random.default_rng(1)
        up = np.where(up > 0, np.clip(np.rint(up + rng.normal(0, a.noise, up.shape)), 1, 255), 0).astype(np.uint8)
        nii = os.path.join(work, name + "_x%d.nii.gz" % f)
        store = os.path.join(work, name + "_x%d.zarr" % f)
        aff = np.diag([1.0 / f, 1.0 / f, 1.0 / f, 1.0])
        nib.save(nib.Nifti1Image(up, aff), nii)
        subprocess.run([a.hewmesh, "-q", "convert", nii, store], check=True)
        mem, st = os.path.join(work, name + "_mem.zarr"), os.path.join(work, name + "_str.zarr")
        base = [a.hewmesh, "-q", "--device", "cpu", "segment", store]
        t_mem, rss_mem = timed(base + ["-o", mem, "--report", mem + ".json"])
        t_str, rss_str = timed(base + ["-o", st, "--stream", "--memory-limit", a.memory_limit, "--report", st + ".json"])
        lm, ls = labels_xyz(mem), labels_xyz(st)
        rep = json.load(open(st + ".json"))["streamed"]
        row = {"config": name, "factor": f, "dims": list(up.shape), "voxels": int(up.size),
               "memory_seconds": t_mem, "memory_peak_rss": rss_mem, "stream_seconds": t_str, "stream_peak_rss": rss_str,
               "stream_blocks": rep["blocks"], "stream_block": rep["block"], "stream_halo": rep["halo"],
               "sample_stride": rep["sample_stride"], "changed_per_sweep": rep["changed_per_sweep"],
               "agree": float((lm == ls).mean()), "agree_brain": float((lm == ls)[brain_up].mean())}
        for key, lab in (("memory", lm), ("stream", ls)):
            row[key + "_sa"] = float((lab == truth_up)[brain_up].mean())
            row[key + "_volume_error_percent"] = [
                100.0 * (float((lab == k).sum()) - float((truth_up == k).sum())) / float((truth_up == k).sum()) for k in (1, 2, 3)]
        print(json.dumps(row), flush=True)
        rows.append(row)
        for p in (mem, st, store, nii):
            subprocess.run(["rm", "-rf", p])
    print("\n| data | voxels | in memory s / peak | streamed s / peak | blocks | agree (brain) | SA memory | SA streamed "
          "| vol. err. memory CSF/GM/WM % | streamed |")
    print("|---|---:|---|---|---:|---:|---:|---:|---|---|")
    for r in rows:
        ve = lambda v: "/".join("%+.1f" % x for x in v)
        print("| %s ×%d | %.1f M | %.1f s / %.2f GB | %.1f s / %.2f GB | %d | %.4f (%.4f) | %.2f | %.2f | %s | %s |" % (
            r["config"], r["factor"], r["voxels"] / 1e6, r["memory_seconds"], r["memory_peak_rss"] / 1e9, r["stream_seconds"],
            r["stream_peak_rss"] / 1e9, r["stream_blocks"], r["agree"], r["agree_brain"], 100 * r["memory_sa"], 100 * r["stream_sa"],
            ve(r["memory_volume_error_percent"]), ve(r["stream_volume_error_percent"])))


if __name__ == "__main__":
    main()
