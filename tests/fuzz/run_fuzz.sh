#!/bin/bash
# Builds the reader fuzzers in BUILD_DIR (configured with clang and -DHEWMESH_FUZZ=ON; configured here if
# it is not yet), makes the seed corpus by code (plus, where python3-meshio is installed, the same meshes as
# meshio writes them: VTU ascii/binary/zlib, Gmsh 2.2 and 4.1 ASCII/binary, Medit, Abaqus) and runs each
# volume-reader fuzzer for SECONDS and each mesh-reader fuzzer and the Zarr reader's for MESH_SECONDS
# (default SECONDS), HEWMESH_FUZZ_JOBS of them at a time (default 2).
# Fails (exit 1) on any crash, leak, timeout, out-of-memory or sanitizer report; the reproducer is left in
# BUILD_DIR/fuzz-out.
# Usage: tests/fuzz/run_fuzz.sh BUILD_DIR SECONDS [MESH_SECONDS]
set -euo pipefail
BUILD=${1:?usage: run_fuzz.sh BUILD_DIR SECONDS [MESH_SECONDS]}
SECONDS_EACH=${2:?usage: run_fuzz.sh BUILD_DIR SECONDS [MESH_SECONDS]}
MESH_SECONDS=${3:-$SECONDS_EACH}
SRC=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$BUILD" && BUILD=$(cd "$BUILD" && pwd)  # absolute: the fuzzers run from inside $BUILD/fuzz-out
if [ ! -f "$BUILD/CMakeCache.txt" ]; then
  CC=clang CXX=clang++ cmake -S "$SRC" -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHEWMESH_FUZZ=ON \
    -DHEWMESH_BUILD_TESTS=ON -DHEWMESH_BUILD_BENCH=OFF > "$BUILD.configure.log" 2>&1 \
    || { cat "$BUILD.configure.log"; exit 1; }
fi
cmake --build "$BUILD" --target hewmesh_fuzz_all -j"${HEWMESH_FUZZ_JOBS:-2}"
BIN=$(dirname "$(find "$BUILD" -name fuzz_nifti -type f -perm -u+x | head -1)")
OUT=$BUILD/fuzz-out
rm -rf "$OUT" && mkdir -p "$OUT"
"$BIN/make_fuzz_seeds" "$OUT/seeds"
PY=${HEWMESH_PYTHON:-/usr/bin/python3}
if "$PY" -c "import meshio" 2> /dev/null; then
  "$PY" - "$OUT/seeds" <<'PY' || echo "note: meshio seeds not written"
import sys, os, meshio
seeds = sys.argv[1]
for name in ("tets", "hexes"):
    m = meshio.read(os.path.join(seeds, "vtu", name + ".vtu"))
    m.cell_data = {"material": m.cell_data["material"]}
    def out(d, f): return os.path.join(seeds, d, "meshio_" + name + f)
    meshio.write(out("vtu", "_zlib.vtu"), m, compression="zlib")
    meshio.write(out("vtu", "_ascii.vtu"), m, binary=False)
    meshio.write(out("vtu", "_raw.vtu"), m, compression=None)
    phys = meshio.Mesh(m.points, m.cells, cell_data={"gmsh:physical": m.cell_data["material"], "gmsh:geometrical": m.cell_data["material"]})
    for fmt in ("gmsh22", "gmsh"):
        for binary in (False, True):
            meshio.write(out("msh", "_%s%s.msh" % (fmt, "b" if binary else "")), phys, file_format=fmt, binary=binary)
    meshio.write(out("medit", ".mesh"), meshio.Mesh(m.points, m.cells, cell_data={"medit:ref": m.cell_data["material"]}))
    meshio.write(out("abaqus", ".inp"), meshio.Mesh(m.points, m.cells))
PY
fi
"$BIN/make_zarr_seeds" "$OUT/seeds"
export HEWMESH_FUZZ_TMP=$OUT
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:allocator_may_return_null=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# fuzz_one NAME SECONDS [LIBFUZZER_OPTION...]: one fuzzer on its own corpus, its exit status in NAME.rc.
fuzz_one() {
  local f=$1 seconds=$2 rc=0
  shift 2
  mkdir -p "$OUT/corpus_$f"
  cp "$OUT/seeds/$f"/* "$OUT/corpus_$f/"
  (cd "$OUT" && "$BIN/fuzz_$f" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -max_len=65536 \
     -print_final_stats=1 -artifact_prefix="$OUT/fuzz_$f-" "$@" "$OUT/corpus_$f") > "$OUT/fuzz_$f.log" 2>&1 || rc=$?
  echo "$rc" > "$OUT/fuzz_$f.rc"
}
# libFuzzer runs on one thread: JOBS fuzzers at a time (default 2) keep the cores busy, each for its full time.
JOBS=${HEWMESH_FUZZ_JOBS:-2}
# The longest first, so that the two at a time end together.
names=(zarr vtu msh medit abaqus nifti nrrd metaimage raw)
for f in "${names[@]}"; do
  seconds=$SECONDS_EACH extra=()
  case $f in vtu|msh|medit|abaqus|zarr) seconds=$MESH_SECONDS ;; esac
  [[ $f == zarr ]] && extra=(-dict="$SRC/tests/fuzz/zarr.dict")
  while (($(jobs -rp | wc -l) >= JOBS)); do wait -n || true; done
  echo "== fuzz_$f for ${seconds}s"
  fuzz_one "$f" "$seconds" "${extra[@]}" &
done
wait
status=0
for f in "${names[@]}"; do
  rc=$(cat "$OUT/fuzz_$f.rc" 2> /dev/null || echo "no status")
  echo "-- fuzz_$f:"
  tail -n 3 "$OUT/fuzz_$f.log"
  if [[ $rc != 0 ]] || grep -qE "ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|SUMMARY: " "$OUT/fuzz_$f.log"; then
    echo "FAIL: fuzz_$f (exit $rc); see $OUT/fuzz_$f.log"
    grep -E "ERROR|runtime error|SUMMARY|Test unit written" "$OUT/fuzz_$f.log" | head -20
    status=1
  fi
done
[ $status -eq 0 ] && echo "all reader fuzzers ran without a finding (volumes ${SECONDS_EACH}s, meshes and Zarr ${MESH_SECONDS}s each, $JOBS at a time)"
exit $status
