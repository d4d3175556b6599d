#!/bin/bash
# Builds the GPU-machine binaries (build-gpu, Release, sm_90 + PTX, no
# -march=native) from a snapshot of the working tree in which only the CUDA
# test folders are kept (other folders may be mid-edit by other engineers),
# then copies the Debian shared libraries the binaries need into .gpu/lib so
# that the device machine, which has none of them, can run them.
#   scripts/gpu/snapshot_build.sh [targets...]
set -euo pipefail
REPO=$(cd "$(dirname "$0")/../.." && pwd)
SNAP=${MPPI_GPU_SNAPSHOT:-/tmp/mppi-gpu-snapshot}
mkdir -p "$SNAP"
# copy (no rsync here): everything but build trees, .git and the carried folders
find "$SNAP" -mindepth 1 -maxdepth 1 -exec rm -rf {} +
(cd "$REPO" && tar cf - --exclude='./build*' --exclude=./.git --exclude=./.gpu --exclude=./.device --exclude=./.gl --exclude=./.whl .) |
  (cd "$SNAP" && tar xf -)
for d in "$SNAP"/tests/*/; do
  case "$(basename "$d")" in cuda|cuda_spike|common|data) ;; *) rm -rf "$d" ;; esac
done
cmake -S "$SNAP" -B "$REPO/build-gpu" -G Ninja -DCMAKE_BUILD_TYPE=Release -DMPPI_CUDA=ON -DMPPI_DDS=OFF >/dev/null
if [ $# -gt 0 ]; then
  cmake --build "$REPO/build-gpu" --target "$@" -j2
else
  cmake --build "$REPO/build-gpu" -j2
fi
# Shared libraries the device lacks (everything outside the CUDA toolkit, libc and the build tree).
mkdir -p "$REPO/.gpu/lib"
find "$REPO/build-gpu/bin" "$REPO/build-gpu/tests" "$REPO/build-gpu/lib" -type f \( -perm -u+x -o -name '*.so*' \) 2>/dev/null |
  xargs -r ldd 2>/dev/null | awk '/=> \//{print $3}' | sort -u |
  grep -v -E '/build-gpu/|/usr/local/cuda|libc\.so|libm\.so|libdl\.so|libpthread|librt\.so|ld-linux|libgcc_s|libstdc\+\+' |
  while read -r lib; do cp -L "$lib" "$REPO/.gpu/lib/"; done
# libstdc++ too: the device's may be older than GCC 12's.
cp -L /lib/x86_64-linux-gnu/libstdc++.so.6 /lib/x86_64-linux-gnu/libgcc_s.so.1 "$REPO/.gpu/lib/"
du -sh "$REPO/build-gpu" "$REPO/.gpu" | cat
