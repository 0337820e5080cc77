"""Runs pytest on the given arguments; exits 77 (ctest's skip) when pytest or the hewmesh module is
missing, so that a build without python3-pytest or without the module skips instead of failing."""
import sys

try:
    import pytest
except ImportError:
    print("skipped: python3-pytest is not installed")
    sys.exit(77)
try:
    import hewmesh  # noqa: F401
except ImportError as e:
    print(f"skipped: the hewmesh Python module cannot be imported ({e}); build it (HEWMESH_BUILD_PYTHON)")
    sys.exit(77)
sys.exit(pytest.main(["-q", "-p", "no:cacheprovider", *sys.argv[1:]]))
