# The setup every command-line test shares (sourced first by tests/cli/test_*.sh, which ctest runs as
# `bash test_X.sh HEWMESH SOURCE_DIR WORK_DIR`): the three arguments under the names the tests use, a
# fresh work folder as the current directory, the Python that has the readers, and the helpers below.
# Shell options stay with each test.
hewmesh=$(realpath "$1"); src=$(realpath "$2"); work=$3
HEWMESH=$hewmesh; BIN=$hewmesh; SRC=$src; WORK=$work
py=${HEWMESH_PYTHON:-/usr/bin/python3}; PY=$py
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1

# Prints the message and ends the test as failed (tests that count failures define their own fail).
fail() { echo "FAIL: $*"; exit 1; }

# needs_python MODULE...: skips the test (exit 77, which ctest reports as skipped) when the Python lacks one.
needs_python() {
  local m
  for m in "$@"; do
    "$py" -c "import $m" 2> /dev/null || { echo "SKIPPED: needs the Python module $m (Debian: python3-$m)"; exit 77; }
  done
}

# has_lavapipe: true when hewmesh finds a Vulkan device. Under CI (CI=true) a missing device fails the
# test instead, so that the GPU half of a test is never skipped there unnoticed.
has_lavapipe() {
  "$hewmesh" --device gpu info > /dev/null 2>&1 && return 0
  [[ ${CI:-} == true ]] && fail "no Vulkan device under CI"
  echo "no Vulkan device: the GPU half is skipped"
  return 1
}
