# The inputs and helpers of the determinism tests (test_determinism.sh: the CPU paths; test_determinism_gpu.sh:
# lavapipe), sourced after lib.sh. Writes blobs.nii.gz (random blobs large enough that the flow's parallel
# sums split into several chunks; tests/engine/flow/test_flow_arrays.cpp checks those sums bit for bit at any
# thread count), image.nii.gz (three nested tissues with noise, for run) and big.nii.gz (for segment).
needs_python nibabel numpy

"$py" - <<'PY'
import numpy as np, nibabel as nib
from numpy.fft import fftn, ifftn
rng = np.random.default_rng(3)
n = 40
k = np.fft.fftfreq(n)
kx, ky, kz = np.meshgrid(k, k, k, indexing="ij")
g = np.exp(-(kx**2 + ky**2 + kz**2) * (2 * np.pi * 3) ** 2 / 2)
fields = [np.real(ifftn(fftn(rng.normal(size=(n, n, n))) * g)) for _ in range(6)]
lab = np.argmax(np.stack(fields), 0).astype(np.uint16)
lab[:2] = 0; lab[-2:] = 0; lab[:, :2] = 0; lab[:, -2:] = 0; lab[:, :, :2] = 0; lab[:, :, -2:] = 0
nib.save(nib.Nifti1Image(lab, np.eye(4)), "blobs.nii.gz")
# An image for hewmesh run: three nested tissues with noise.
m = 32; z, y, x = np.mgrid[0:m, 0:m, 0:m]
r = np.sqrt((x - 15.5) ** 2 + (y - 15.5) ** 2 + (z - 15.5) ** 2)
img = np.where(r < 7, 150.0, np.where(r < 10, 100.0, np.where(r < 13, 50.0, 0.0)))
img += np.random.default_rng(1).normal(0, 4, img.shape) * (r < 13)
nib.save(nib.Nifti1Image(img.astype(np.float32), np.diag([1.5, 1.5, 1.5, 1.0])), "image.nii.gz")
# For segment: 72^3 voxels (the centroid sums then span several fixed chunks) under a smooth field.
m = 72; z, y, x = np.mgrid[0:m, 0:m, 0:m]
r = np.sqrt((x - 35.5) ** 2 + (y - 35.5) ** 2 + (z - 35.5) ** 2)
img = np.where(r < 15, 150.0, np.where(r < 23, 100.0, np.where(r < 31, 50.0, 0.0))) * (1 + 0.002 * (x - 36))
img += np.random.default_rng(2).normal(0, 8, img.shape) * (r < 31)
nib.save(nib.Nifti1Image(img.astype(np.float32), np.eye(4)), "big.nii.gz")
PY

digest() { md5sum "$@" | awk '{print $1}' | tr '\n' ' '; }
# same NAME N CMD...: runs CMD N times (its outputs go to files named in OUTS), all digests equal; prints
# the digest. Called as $(same ...), so a failure is told on stderr.
same_fail() { echo "FAIL: $*" >&2; exit 1; }
same() {
  local name=$1 n=$2; shift 2
  local first="" d
  for ((i = 1; i <= n; i++)); do
    local rc=0
    "$@" > "log_${name}_$i.txt" 2>&1 || rc=$?
    ((rc == 0)) || { cat "log_${name}_$i.txt" >&2; same_fail "$name run $i exited $rc"; }
    d=$(digest $OUTS)
    if [[ -z $first ]]; then first=$d; elif [[ $d != "$first" ]]; then same_fail "$name: run $i differs ($d vs $first)"; fi
  done
  echo "$first"
}

