#!/bin/bash
# Builds the GPU timing sweep (cuda_bench, with mppi_core and the plugins it
# loads) of an earlier commit into .gpu/base, for the A/B phase of
# scripts/gpu/run_device.sh (`ab`: that build against build-gpu, alternating,
# on the same machine). Same flags as scripts/gpu/snapshot_build.sh (Release,
# sm_90 + PTX); run that script too, it copies the shared libraries both builds
# need into .gpu/lib.
#   scripts/gpu/base_build.sh [commit, default 13f90ed]
# Layout: .gpu/base/tests/cuda_bench, .gpu/base/bin/mppi_bench, .gpu/base/config (that commit's
# configs), .gpu/base/lib (libmppi_core, mppi/plugins).
set -euo pipefail
REPO=$(cd "$(dirname "$0")/../.." && pwd)
COMMIT=${1:-13f90ed}
SNAP=${MPPI_GPU_BASE_SNAPSHOT:-/tmp/mppi-gpu-base-snapshot}
BUILD=${MPPI_GPU_BASE_BUILD:-$REPO/build-gpu-base}
rm -rf "$SNAP"
mkdir -p "$SNAP"
git -C "$REPO" archive "$COMMIT" | tar -x -C "$SNAP"
for d in "$SNAP"/tests/*/; do
  case "$(basename "$d")" in cuda|cuda_spike|common|data) ;; *) rm -rf "$d" ;; esac
done
cmake -S "$SNAP" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DMPPI_CUDA=ON -DMPPI_DDS=OFF >/dev/null
plugins=$(ninja -C "$BUILD" -t targets all | sed -n 's#^\(lib/mppi/plugins/[^:]*\.so\):.*#\1#p')
cmake --build "$BUILD" --target cuda_bench mppi_bench -j2 -- $plugins
rm -rf "$REPO/.gpu/base"
mkdir -p "$REPO/.gpu/base/tests" "$REPO/.gpu/base/bin" "$REPO/.gpu/base/lib/mppi/plugins"
cp "$BUILD/tests/cuda/cuda_bench" "$REPO/.gpu/base/tests/"
cp "$BUILD/bin/mppi_bench" "$REPO/.gpu/base/bin/"
cp -r "$SNAP/config" "$REPO/.gpu/base/config"  # the configs in that commit's format
cp -P "$BUILD"/lib/libmppi_core.so* "$REPO/.gpu/base/lib/"
cp "$BUILD"/lib/mppi/plugins/*.so "$REPO/.gpu/base/lib/mppi/plugins/"
echo "$COMMIT $(git -C "$REPO" rev-parse --short "$COMMIT")" >"$REPO/.gpu/base/COMMIT"
du -sh "$REPO/.gpu/base" | cat
