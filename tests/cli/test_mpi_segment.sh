#!/bin/bash
# mpirun -np N hewmesh segment IN.zarr -o OUT.zarr --stream (pipeline/mpi_world.h): phase 2's blocks shared
# among N ranks (block t on rank t mod N) give, for N = 1, 2, 3, 4 and 8, a label store equal to the one
# process's bit for bit (every pyramid level's voxels, every .zarray and .zattrs), and a report with the
# same frozen globals and per-sweep changed counts, the ranks and each rank's blocks; so do a slab tiling
# (1x1x4 blocks, at np 3 and at np 8, where half the ranks get none) and a 2x2x2 tiling at np 3. An output
# that cannot be written, under mpirun -np 2: exit 2, one line, nothing written, no hang.
# Skipped (77) when mpirun is absent or hewmesh was built without MPI.
# Usage: bash test_mpi_segment.sh HEWMESH_BINARY SOURCE_DIR WORK_DIR
set -u
source "$(dirname "$0")/lib.sh"
needs_python zarr numpy
command -v mpirun > /dev/null || { echo "SKIPPED: no mpirun (Debian: openmpi-bin)"; exit 77; }
"$HEWMESH" --device cpu info | grep -q "^mpi: built in" || { echo "SKIPPED: hewmesh was built without MPI (HEWMESH_MPI=OFF)"; exit 77; }
# Open MPI as root in a container, with more ranks than cores.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl_vader_single_copy_mechanism=none
mpi() { timeout 120 mpirun -q --oversubscribe -np "$@"; }

# A 70x53x61 phantom in chunks of 16 (no side a multiple of the chunk).
"$HEWMESH" -q --device cpu bench segment --dims 70,53,61 --chunk 16 --store st --keep > bench.json 2> err.txt \
  || fail "bench segment: $(cat err.txt)"
seg=(--device cpu segment st/phantom.zarr --stream --chunks 16,16,16)

# run NAME NP BLOCK: one process (NP 0) or mpirun -np NP, one thread per rank, into NAME.zarr and NAME.json.
run() {
  local name=$1 np=$2 block=$3
  if ((np == 0)); then
    "$HEWMESH" -q --threads 2 "${seg[@]}" -o "$name.zarr" --stream-block "$block" --report "$name.json" 2> err.txt \
      || fail "$name: $(cat err.txt)"
  else
    mpi "$np" "$HEWMESH" -q --threads 1 "${seg[@]}" -o "$name.zarr" --stream-block "$block" --report "$name.json" 2> err.txt \
      || fail "$name (mpirun -np $np): exit $?: $(cat err.txt)"
  fi
}

# same REF NAME NP: NAME.zarr equals REF.zarr file for file (metadata) and level for level (voxels); the
# reports agree on the globals and the changed counts; NAME's report names NP ranks and their blocks.
same() {
  "$PY" - "$@" <<'PY' || fail "mpirun -np $3: $2 differs from $1"
import json, os, sys, zarr, numpy as np
ref, name, np_ = sys.argv[1], sys.argv[2], int(sys.argv[3])
def meta(store):
    out = {}
    for d, _, files in os.walk(store):
        for f in files:
            if f.startswith(".z"):
                out[os.path.relpath(os.path.join(d, f), store)] = open(os.path.join(d, f), "rb").read()
    return out
m0, m1 = meta(ref + ".zarr"), meta(name + ".zarr")
assert m0 == m1, sorted(k for k in set(m0) | set(m1) if m0.get(k) != m1.get(k))
g0, g1 = zarr.open(ref + ".zarr", mode="r")["labels/segmentation"], zarr.open(name + ".zarr", mode="r")["labels/segmentation"]
levels = sorted(g0.array_keys())
assert len(levels) >= 2 and levels == sorted(g1.array_keys()), (levels, sorted(g1.array_keys()))
for k in levels:
    a, b = g0[k][:], g1[k][:]
    assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b), f"level {k}: {(a != b).sum()} voxels differ"
r0, r1 = json.load(open(ref + ".json")), json.load(open(name + ".json"))
s0, s1 = r0["streamed"], r1["streamed"]
for key in ("dims", "block", "blocks", "halo", "sample_stride", "changed_per_sweep"):
    assert s0[key] == s1[key], (key, s0[key], s1[key])
for key in ("centroids", "bias_coefficients", "offsets", "lambda", "intensity_lo", "intensity_hi", "noise_filter_weight"):
    assert s0["frozen"][key] == s1["frozen"][key], (key, s0["frozen"][key], s1["frozen"][key])
assert s0["frozen"]["bias_degree"] > 0 and len(s0["frozen"]["bias_coefficients"]) > 1, "the phantom should need a bias field"
assert r0["class_voxels"] == r1["class_voxels"] and s0["merge"] == s1["merge"]
assert s1["ranks"] == max(np_, 1), s1["ranks"]
n = s1["blocks"]
want = [len(range(r, n, max(np_, 1))) for r in range(max(np_, 1))]
assert s1["blocks_per_rank"] == want, (s1["blocks_per_rank"], want)
PY
}

# Cubes of 32: 3x2x2 = 12 blocks (at np 8, ranks 0-3 do two and 4-7 one).
run ref 0 32
"$PY" -c "import json; s = json.load(open('ref.json'))['streamed']; assert s['blocks'] == 12 and s['ranks'] == 1, s" \
  || fail "the reference should have 12 blocks on one rank"
for np in 1 2 3 4 8; do
  run np$np "$np" 32
  same ref np$np "$np"
done
# A slab tiling, 1x1x4 blocks of 70x53x16 (at np 8 four ranks have none), and a 2x2x2 tiling of 48x32x32.
run slab_ref 0 80,64,16
run slab3 3 80,64,16
same slab_ref slab3 3
run slab8 8 80,64,16
same slab_ref slab8 8
run oct_ref 0 48,32,32
run oct3 3 48,32,32
same oct_ref oct3 3
"$PY" -c "
import json
assert json.load(open('slab_ref.json'))['streamed']['block'] == [70, 53, 16]
assert json.load(open('oct_ref.json'))['streamed']['blocks'] == 8" || fail "the slab and 2x2x2 tilings"

# An output that cannot be written (an existing folder that is not a Zarr store): every rank exits 2,
# one line on stderr, the folder as it was, no temporary left beside it.
mkdir notzarr.zarr && echo kept > notzarr.zarr/file
rc=0
mpi 2 "$HEWMESH" --threads 1 "${seg[@]}" -o notzarr.zarr > out.txt 2> err.txt || rc=$?
((rc == 2)) || fail "unwritable output under mpirun -np 2: exit $rc, expected 2 ($(cat err.txt))"
[ "$(grep -c . err.txt)" -eq 1 ] && grep -q "^hewmesh: error: .*notzarr.zarr" err.txt || fail "expected one line on stderr, got: $(cat err.txt)"
[ "$(cat notzarr.zarr/file)" = kept ] && [ "$(ls -A notzarr.zarr)" = file ] || fail "the refused run touched notzarr.zarr"
[ -z "$(ls -A | grep -v -e '^st$' -e '\.zarr$' -e '\.json$' -e '\.txt$')" ] || fail "left behind: $(ls -A)"
# A non-Zarr output under mpirun: refused on every rank, printed once.
rc=0
mpi 2 "$HEWMESH" --threads 1 --device cpu segment st/phantom.zarr -o x.nii.gz > out.txt 2> err.txt || rc=$?
((rc == 2)) && [ "$(grep -c . err.txt)" -eq 1 ] || fail "a NIfTI output under mpirun: exit $rc, $(cat err.txt)"
[ ! -e x.nii.gz ] || fail "a refused run wrote x.nii.gz"
echo PASS
