#!/usr/bin/env bash
# roomex set-up: installs the Debian 12 packages that are missing, configures and builds
# with ccache, then does what was asked:
#   bash scripts/setup.sh build   only install and build
#   bash scripts/setup.sh run     ... then explore the bundled office world (runs/latest/)
#   bash scripts/setup.sh test    ... then run every test
# Extra arguments after `run` go to `roomex explore`.
set -euo pipefail
cd "$(dirname "$0")/.."
what="${1:-build}"
shift || true

packages=(
  build-essential cmake ninja-build ccache pkg-config
  libpcl-dev libeigen3-dev libopencv-dev libcgal-dev libgmp-dev libmpfr-dev
  liboctomap-dev libfcl-dev libembree-dev libyaml-cpp-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libopenmpi-dev
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "roomex setup: installing ${missing[*]}"
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "roomex setup: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
    sudo=sudo
  fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

build_type="${ROOMEX_BUILD_TYPE:-Release}"
export CCACHE_DIR="${CCACHE_DIR:-$HOME/.cache/ccache}"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE="$build_type" ${ROOMEX_CMAKE_ARGS:-} >/dev/null
# Two cores and heavy headers (PCL, CGAL): two jobs at most.
cmake --build build -j 2

case "$what" in
  build) ;;
  run) ./build/apps/roomex explore "$@" ;;
  # The tests' files (build/test_tmp) start empty, and stay only when a test failed. A
  # test that mounts a small tmpfs there (a full disk, as root) and dies before it
  # unmounts must not make the folder impossible to remove.
  test) clear_test_tmp() {
          awk -v d="$PWD/build/test_tmp/" 'index($2, d) == 1 {print $2}' /proc/mounts 2>/dev/null |
            xargs -r umount 2>/dev/null || true
          rm -rf build/test_tmp
        }
        clear_test_tmp
        ctest --test-dir build --output-on-failure -j 2
        clear_test_tmp ;;
  *) echo "usage: bash scripts/setup.sh [build|run|test]" >&2; exit 2 ;;
esac
