#!/bin/bash
# Builds the Zarr fuzzer in BUILD_DIR (configured with clang and -DHEWMESH_FUZZ=ON; configured here if it
# is not yet), makes its seed corpus by code (make_zarr_seeds) and runs fuzz_zarr for SECONDS. Fails
# (exit 1) on any crash, leak, timeout, out-of-memory or sanitizer report; the reproducer is left in
# BUILD_DIR/fuzz-zarr-out.
# Usage: tests/fuzz/run_fuzz_zarr.sh BUILD_DIR SECONDS
set -euo pipefail
BUILD=${1:?usage: run_fuzz_zarr.sh BUILD_DIR SECONDS}
SECONDS_EACH=${2:?usage: run_fuzz_zarr.sh BUILD_DIR SECONDS}
SRC=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$BUILD" && BUILD=$(cd "$BUILD" && pwd)
if [ ! -f "$BUILD/CMakeCache.txt" ]; then
  CC=clang CXX=clang++ cmake -S "$SRC" -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHEWMESH_FUZZ=ON \
    -DHEWMESH_BUILD_TESTS=ON -DHEWMESH_BUILD_BENCH=OFF -DHEWMESH_BUILD_VIEWER=OFF > "$BUILD.configure.log" 2>&1 \
    || { cat "$BUILD.configure.log"; exit 1; }
fi
cmake --build "$BUILD" --target fuzz_zarr make_zarr_seeds -j"${HEWMESH_FUZZ_JOBS:-2}"
BIN=$(dirname "$(find "$BUILD" -name fuzz_zarr -type f -perm -u+x | head -1)")
OUT=$BUILD/fuzz-zarr-out
rm -rf "$OUT" && mkdir -p "$OUT/corpus"
"$BIN/make_zarr_seeds" "$OUT/seeds"
cp "$OUT/seeds/zarr"/* "$OUT/corpus/"
export HEWMESH_FUZZ_TMP=$OUT
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:allocator_may_return_null=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
echo "== fuzz_zarr for ${SECONDS_EACH}s"
set +e
(cd "$OUT" && "$BIN/fuzz_zarr" -max_total_time="$SECONDS_EACH" -rss_limit_mb=2048 -timeout=10 -max_len=65536 \
   -dict="$SRC/tests/fuzz/zarr.dict" -print_final_stats=1 -artifact_prefix="$OUT/fuzz_zarr-" "$OUT/corpus") > "$OUT/fuzz_zarr.log" 2>&1
rc=$?
set -e
tail -n 3 "$OUT/fuzz_zarr.log"
if [ $rc -ne 0 ] || grep -qE "ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|SUMMARY: " "$OUT/fuzz_zarr.log"; then
  echo "FAIL: fuzz_zarr (exit $rc); see $OUT/fuzz_zarr.log"
  grep -E "ERROR|runtime error|SUMMARY|Test unit written" "$OUT/fuzz_zarr.log" | head -20
  exit 1
fi
echo "fuzz_zarr ran ${SECONDS_EACH}s without a finding"
