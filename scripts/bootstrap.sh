#!/usr/bin/env bash
# Set-up, build and run in one step, on Debian 12 (as root, or with sudo).
#   scripts/bootstrap.sh main   install what is missing, build, fly the main mission (3D, partially observable)
#   scripts/bootstrap.sh test   install what is missing, build, run the whole test suite
#   scripts/bootstrap.sh deps   only install the missing Debian packages
# Environment: BUILD_DIR (default build), JOBS (default: all cores), MPPI_CUDA (AUTO|ON|OFF).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-$(nproc)}

install_deps() {
  local missing=()
  while read -r pkg; do
    [[ -z "$pkg" || "$pkg" == \#* ]] && continue
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
  done < scripts/debian-packages.txt
  if ((${#missing[@]})); then
    echo "bootstrap: installing ${missing[*]}"
    local SUDO=""
    [[ $(id -u) -ne 0 ]] && SUDO=sudo
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
  install_node_test_deps
}

# Test-only: the official MCAP reader and Foxglove WebSocket client (tests/node,
# pinned in its package-lock.json). Node comes from Debian when no node is
# there; without node the observability tests skip visibly.
install_node_test_deps() {
  if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
    local SUDO=""
    [[ $(id -u) -ne 0 ]] && SUDO=sudo
    { $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends nodejs npm; } ||
      echo "bootstrap: nodejs/npm not installed: the MCAP and Foxglove reader tests will skip"
  fi
  if command -v npm >/dev/null && [[ ! -f tests/node/node_modules/.package-lock.json ||
        tests/node/package-lock.json -nt tests/node/node_modules/.package-lock.json ]]; then
    (cd tests/node && npm ci --no-audit --no-fund --loglevel=error) ||
      echo "bootstrap: npm ci in tests/node failed: the MCAP and Foxglove reader tests will skip"
  fi
}

configure_and_build() {
  cmake -S "$ROOT" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DMPPI_CUDA="${MPPI_CUDA:-AUTO}" \
        -DMPPI_BUILD_TESTS="${1:-ON}"
  cmake --build "$BUILD_DIR" -j "$JOBS"
}

case "${1:-}" in
  deps) install_deps ;;
  main)
    install_deps
    configure_and_build OFF
    "$BUILD_DIR/bin/mppi_run" config/forest_3d_poc.yaml --output out/forest_3d_poc
    echo "figures: out/forest_3d_poc/*.png   summary: out/forest_3d_poc/summary.json"
    ;;
  test)
    install_deps
    configure_and_build ON
    ctest --test-dir "$BUILD_DIR" -j "$JOBS" --output-on-failure --timeout 900
    ;;
  *) echo "usage: $0 main|test|deps" >&2; exit 2 ;;
esac
