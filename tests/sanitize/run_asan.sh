#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer (+ LeakSanitizer) on the whole suite: configures BUILD_DIR
# with -DHEWMESH_SANITIZE=ON (gcc), builds everything the tests use and runs every ctest test in it (the
# engine, host, pipeline and viewer Catch2 tests, the command-line tests, which run the sanitised hewmesh,
# and the Python tests, which load the sanitised module into Python with the ASan runtime preloaded).
# Any report fails its test: ASan and UBSan halt on the first error, LSan reports leaks at exit
# (suppressions for libraries outside the project in tests/sanitize/lsan.supp).
# Usage: tests/sanitize/run_asan.sh BUILD_DIR [CTEST_ARGS...]
set -euo pipefail
BUILD=${1:?usage: run_asan.sh BUILD_DIR [CTEST_ARGS...]}
shift
SRC=$(cd "$(dirname "$0")/../.." && pwd)
if [[ ! -f $BUILD/CMakeCache.txt ]]; then
  cmake -S "$SRC" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DHEWMESH_SANITIZE=ON \
    > "$BUILD.configure.log" 2>&1 || { cat "$BUILD.configure.log"; exit 1; }
fi
t0=$SECONDS
cmake --build "$BUILD" -j"${HEWMESH_ASAN_JOBS:-2}"
echo "asan: built in $((SECONDS - t0)) s"
# halt_on_error: the first report ends the program with a failure; detect_stack_use_after_return is off
# (it multiplies the stack of every TBB worker); UBSan prints the stack and stops.
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:detect_stack_use_after_return=0:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:${UBSAN_OPTIONS:-}"
export LSAN_OPTIONS="suppressions=$SRC/tests/sanitize/lsan.supp:print_suppressions=0:${LSAN_OPTIONS:-}"
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
# Tests that bound a command's resident memory skip that bound (ASan's shadow memory is resident).
export HEWMESH_SANITIZED=1
t0=$SECONDS
ctest --test-dir "$BUILD" --output-on-failure -j"${HEWMESH_ASAN_JOBS:-2}" "$@"
echo "asan: the whole suite passed under ASan+UBSan in $((SECONDS - t0)) s"
