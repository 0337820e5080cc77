#!/usr/bin/env bash
# `--features` on the command line: `hewmesh mesh --flow gho --features` on a turned cube gives a mesh that
# `hewmesh check` accepts and that differs from the flow alone (the step ran), its boundary lies closer to
# the cube's true faces and edges, and --features with another flow is refused before any work (exit 2).
set -uo pipefail
source "$(dirname "$0")/lib.sh"
needs_python numpy nibabel meshio

"$py" - <<'PY'
import numpy as np, nibabel as nib
n = 40; c = (n - 1) / 2; h = 10.3
a, b = np.radians(23), np.radians(31)
rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
r = rz @ rx
z, y, x = np.mgrid[0:n, 0:n, 0:n]
p = np.stack([x - c, y - c, z - c], -1) @ r  # coordinates in the cube's frame
lab = (np.abs(p).max(-1) < h).astype(np.uint16)
nib.save(nib.Nifti1Image(lab.transpose(2, 1, 0).copy(), np.eye(4)), "cube.nii.gz")
np.save("rot.npy", r)
PY
[[ -s cube.nii.gz ]] || fail "could not make the cube"

"$hewmesh" -q mesh cube.nii.gz -o plain.vtu --flow gho || fail "mesh --flow gho failed"
"$hewmesh" -q mesh cube.nii.gz -o sharp.vtu --flow gho --features || fail "mesh --flow gho --features failed"
"$hewmesh" -q check plain.vtu > /dev/null || fail "check refused the flow's mesh"
"$hewmesh" -q check sharp.vtu > /dev/null || fail "check refused the mesh with the feature step"
cmp -s plain.vtu sharp.vtu && fail "--features changed nothing"

# Distance of boundary vertices to the true cube: the feature step must not be farther on the whole and
# must be closer at the worst vertex.
"$py" - <<'PY' || fail "the feature step did not bring the boundary closer to the cube"
import numpy as np, meshio
r = np.load("rot.npy"); c = (40 - 1) / 2; h = 10.3
def boundary_distance(path):
    m = meshio.read(path)
    tets = m.cells_dict["tetra"]
    faces = np.sort(np.concatenate([tets[:, [1, 2, 3]], tets[:, [0, 2, 3]], tets[:, [0, 1, 3]], tets[:, [0, 1, 2]]]), axis=1)
    u, k = np.unique(faces, axis=0, return_counts=True)
    v = np.unique(u[k == 1])
    q = np.abs((m.points[v] - c) @ r)  # world = voxel index; in the cube's frame
    out = np.maximum(q - h, 0)
    d = np.where((q < h).all(1), h - q.max(1), np.linalg.norm(out, axis=1))
    return d.max(), np.sqrt((d ** 2).mean())
hp, rp = boundary_distance("plain.vtu")
hs, rs = boundary_distance("sharp.vtu")
print(f"Hausdorff {hp:.3f} -> {hs:.3f}, RMS {rp:.3f} -> {rs:.3f}")
assert hs < hp and rs <= rp * 1.05, (hp, hs, rp, rs)
PY

"$hewmesh" mesh cube.nii.gz -o x.vtu --flow gho-iso --features 2> err.txt
rc=$?
[[ $rc -eq 2 ]] || fail "--features with gho-iso: exit $rc, expected 2"
grep -q -- "--features" err.txt || fail "the message does not name --features: $(cat err.txt)"
[[ -e x.vtu ]] && fail "a mesh was written"
echo OK
