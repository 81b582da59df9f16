#!/usr/bin/env bash
# pilelab set-up for a fresh Debian 12 machine.
#   ./setup.sh            install the Debian packages pilelab uses (if missing), configure and build
#                         a Release build in build/ (warnings are errors)
#   ./setup.sh --no-build only install the packages
#   ./setup.sh --sanitize install the packages, then build pilelab and its command-line tests
#                         (tests/apps) with AddressSanitizer and UBSan (-O1) in build-asan/: the
#                         second half of the README's test command (ctest --test-dir build-asan)
# Idempotent: packages already installed are not touched, and a configured build/ is reused.
set -euo pipefail
cd "$(dirname "$0")"

PACKAGES=(
  # toolchain
  build-essential cmake git pkg-config clang-format
  # sim/: vectors, quaternions, inertia tensors, fits; Voronoi tessellation
  libeigen3-dev voro++-dev
  # data/: every binary file is HDF5; h5py reads run files in a test
  libhdf5-dev hdf5-tools python3-h5py python3-numpy
  # vision/: photos and videos
  libopencv-dev libjpeg-dev
  # render/: off-screen GL and plots
  libosmesa6-dev libplplot-dev plplot-driver-cairo
  # calib/: optimisation; sweeps across ranks
  libnlopt-cxx-dev libopenmpi-dev openmpi-bin
  # apps/ and tests/
  libtomlplusplus-dev libcli11-dev catch2
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  echo "setup.sh: installing ${#missing[@]} Debian packages: ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
[ "${1:-}" = "--no-build" ] && exit 0

# ccache, if the machine has it, makes rebuilds of unchanged files free (not installed by this script)
LAUNCHER=()
command -v ccache >/dev/null 2>&1 && LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
if [ "${1:-}" = "--sanitize" ]; then
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE=-O1 \
    -DPILELAB_SANITIZE=ON -DPILELAB_TEST_DIRS=apps "${LAUNCHER[@]}" >/dev/null
  cmake --build build-asan -j"$(nproc)" --target pilelab test_apps
  echo "setup.sh: built build-asan/bin/pilelab and tests/apps with AddressSanitizer + UBSan"
  exit 0
fi
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPILELAB_WERROR=ON "${LAUNCHER[@]}" >/dev/null
cmake --build build -j"$(nproc)"
echo "setup.sh: built build/bin/pilelab"
