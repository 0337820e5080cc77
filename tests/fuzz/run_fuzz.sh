#!/bin/bash
# Builds the volume-reader fuzzers in BUILD_DIR (configured with clang and -DHEWMESH_FUZZ=ON; configured
# here if it is not yet), makes the seed corpus by code and runs each fuzzer for SECONDS. Fails (exit 1)
# on any crash, leak, timeout, out-of-memory or sanitizer report; the reproducer is left in BUILD_DIR/fuzz-out.
# Usage: tests/fuzz/run_fuzz.sh BUILD_DIR SECONDS
set -euo pipefail
BUILD=${1:?usage: run_fuzz.sh BUILD_DIR SECONDS}
SECONDS_EACH=${2:?usage: run_fuzz.sh BUILD_DIR SECONDS}
SRC=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$BUILD" && BUILD=$(cd "$BUILD" && pwd)  # absolute: the fuzzers run from inside $BUILD/fuzz-out
if [ ! -f "$BUILD/CMakeCache.txt" ]; then
  CC=clang CXX=clang++ cmake -S "$SRC" -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHEWMESH_FUZZ=ON \
    -DHEWMESH_BUILD_TESTS=ON -DHEWMESH_BUILD_BENCH=OFF > "$BUILD.configure.log" 2>&1 \
    || { cat "$BUILD.configure.log"; exit 1; }
fi
cmake --build "$BUILD" --target hewmesh_fuzz_all -j"$(nproc)"
BIN=$(dirname "$(find "$BUILD" -name fuzz_nifti -type f -perm -u+x | head -1)")
OUT=$BUILD/fuzz-out
rm -rf "$OUT" && mkdir -p "$OUT"
"$BIN/make_fuzz_seeds" "$OUT/seeds"
export HEWMESH_FUZZ_TMP=$OUT
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:allocator_may_return_null=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
status=0
for f in nifti nrrd metaimage raw; do
  mkdir -p "$OUT/corpus_$f"
  cp "$OUT/seeds/$f"/* "$OUT/corpus_$f/"
  echo "== fuzz_$f for ${SECONDS_EACH}s"
  set +e
  (cd "$OUT" && "$BIN/fuzz_$f" -max_total_time="$SECONDS_EACH" -rss_limit_mb=2048 -timeout=10 -max_len=65536 \
     -print_final_stats=1 -artifact_prefix="$OUT/fuzz_$f-" "$OUT/corpus_$f") > "$OUT/fuzz_$f.log" 2>&1
  rc=$?
  set -e
  tail -n 3 "$OUT/fuzz_$f.log"
  if [ $rc -ne 0 ] || grep -qE "ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|SUMMARY: " "$OUT/fuzz_$f.log"; then
    echo "FAIL: fuzz_$f (exit $rc); see $OUT/fuzz_$f.log"
    grep -E "ERROR|runtime error|SUMMARY|Test unit written" "$OUT/fuzz_$f.log" | head -20
    status=1
  fi
done
[ $status -eq 0 ] && echo "all volume-reader fuzzers ran ${SECONDS_EACH}s each without a finding"
exit $status
