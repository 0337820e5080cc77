#!/usr/bin/env bash
# ThreadSanitizer build of the engine and pipeline tests (gcc -fsanitize=thread, -O1, -g1: line tables for
# the reports, a quarter less to compile than -g) in BUILD_DIR, and a
# run of the tests that exercise the project's own threads: the improver's parts and its cancellation on
# every part's thread, the flow's sums at 1, 2 and 4 threads, the pipeline (the hex stage on its own thread
# beside the tet stages, the background writers). Any report fails the run (halt_on_error, exit 66).
# TBB loops run on one thread in this build (tests/support/catch_main.cpp; why: tests/sanitize/README.md).
# Usage: tests/sanitize/run_tsan.sh BUILD_DIR
set -euo pipefail
BUILD=${1:?usage: run_tsan.sh BUILD_DIR}
SRC=$(cd "$(dirname "$0")/../.." && pwd)
if [[ ! -f $BUILD/CMakeCache.txt ]]; then
  cmake -S "$SRC" -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
    -DHEWMESH_TSAN=ON -DHEWMESH_BUILD_VIEWER=OFF -DHEWMESH_BUILD_BENCH=OFF -DHEWMESH_BUILD_PYTHON=OFF \
    > "$BUILD.configure.log" 2>&1 || { cat "$BUILD.configure.log"; exit 1; }
fi
cmake --build "$BUILD" --target test_engine_threads test_pipeline -j"${HEWMESH_TSAN_JOBS:-2}"
export TSAN_OPTIONS="halt_on_error=1 exitcode=66 second_deadlock_stack=1 ${TSAN_OPTIONS:-}"
export HEWMESH_CTEST=1 XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
BIN=$BUILD/bin
run() {  # run EXE SPEC...: one Catch2 run, timed
  local t0=$SECONDS
  "$BIN/$1" "${@:2}" -w NoTests --reporter compact || { echo "tsan: $1 ${*:2} failed (exit $?)"; exit 1; }
  echo "tsan: $1 ${*:2}: clean in $((SECONDS - t0)) s"
}
run test_engine_threads "[parts]"
run test_engine_threads "the improver reports monotone fractions up to 1*"
run test_engine_threads "a cancel request stops the improver at the poll that sees it*"
run test_engine_threads "[determinism]"
run test_pipeline "[pipeline]"
echo "tsan: clean"
