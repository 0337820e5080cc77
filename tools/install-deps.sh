#!/usr/bin/env bash
# Installs hewmesh's build and test dependencies from Debian 12 packages (idempotent; needs root or sudo).
#   --peers  also the benchmark peers (tools/bench): CGAL Mesh_3 (libcgal-dev), TetGen, dipy's HMRF
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers glslang-tools vulkan-tools
  libeigen3-dev libopenmesh-dev libglfw3-dev libimgui-dev catch2 zlib1g-dev xvfb xauth
  libnifti2-dev libcli11-dev nlohmann-json3-dev libfmt-dev libtbb-dev libstb-dev libblosc-dev libzstd-dev
  python3 python3-numpy python3-nibabel python3-meshio python3-jsonschema python3-zarr python3-numcodecs gmsh
  clang libclang-rt-14-dev
  chromium  # headless, for the report page's browser test (tests/cli/test_report_html.sh)
  mricron-data
  python3-dev pybind11-dev python3-pybind11 python3-pytest python3-matplotlib
  openmpi-bin libopenmpi-dev  # mpirun -np N hewmesh segment --stream (HEWMESH_MPI; tests/cli/test_mpi_segment.sh)
)
if [[ ${1:-} == --peers ]]; then
  packages+=(libcgal-dev tetgen python3-dipy)
elif [[ -n ${1:-} ]]; then
  echo "usage: $0 [--peers]" >&2
  exit 2
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  SUDO=""
  [[ $(id -u) -eq 0 ]] || SUDO=sudo
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
