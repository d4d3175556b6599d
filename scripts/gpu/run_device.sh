#!/bin/bash
# The one script for the GPU machine. Builds nothing there: it runs what
# scripts/gpu/snapshot_build.sh built here (build-gpu, carried with .gpu).
#   run (device tool): carry build-gpu and .gpu, command:
#     bash scripts/gpu/run_device.sh [tests] [bench] [mission]   (default: all three)
# Writes into $OUT (at most 8 files come back): nvidia-smi.txt, tests.log,
# cuda_bench.txt, cuda_bench.json, mppi_bench.txt, mission.log, mission.tgz.
set -u
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
OUT=${OUT:-$ROOT/out/gpu}
mkdir -p "$OUT"
export LD_LIBRARY_PATH="$ROOT/.gpu/lib:$ROOT/build-gpu/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export MPPI_PLUGIN_PATH="$ROOT/build-gpu/lib/mppi/plugins"
B="$ROOT/build-gpu"
phases=${*:-tests bench mission}
{ nvidia-smi; nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.max.sm,clocks.mem,power.limit --format=csv; } \
  >"$OUT/nvidia-smi.txt" 2>&1
echo "== $(head -c 300 "$OUT/nvidia-smi.txt" | grep -m1 -i driver)"
for phase in $phases; do
  case $phase in
  tests)
    echo "== tests"
    { timeout 120 "$B/tests/test_cuda_spike"; echo "rc=$?";
      timeout 180 "$B/tests/test_cuda_backend"; echo "rc=$?"; } >"$OUT/tests.log" 2>&1
    grep -E "^\[  (PASSED|FAILED|SKIPPED) |^\[ (sampler|dynamics|parity|closed)|rc=|Failure|Expected|Which is|error" \
      "$OUT/tests.log" | head -60
    ;;
  bench)
    echo "== cuda_bench sweep"
    timeout 240 "$B/tests/cuda/cuda_bench" --json "$OUT/cuda_bench.json" --cpu-baseline ${BENCH_ARGS:-} \
      >"$OUT/cuda_bench.txt" 2>&1
    echo "rc=$?" >>"$OUT/cuda_bench.txt"
    cat "$OUT/cuda_bench.txt"
    echo "== mppi_bench (YAML pipeline of the 3D POC mission), cuda then cpu"
    mkdir -p "$OUT/mission"
    { for be in cuda cpu; do
        timeout 60 "$B/bin/mppi_bench" "$ROOT/config/forest_3d_poc.yaml" --backend $be --iterations 300 --warmup 30 \
          --json "$OUT/mission/mppi_bench_$be.json"; echo "rc=$?"; done; } >"$OUT/mppi_bench.txt" 2>&1
    tail -40 "$OUT/mppi_bench.txt"
    ;;
  mission)
    echo "== 3D POC mission, 3 trials per backend"
    mkdir -p "$OUT/mission"
    { for be in cuda cpu; do
        timeout ${MISSION_TIMEOUT:-120} "$B/bin/mppi_run" "$ROOT/config/forest_3d_poc.yaml" --backend $be --trials 3 \
          --jobs 3 --no-plots --output "$OUT/mission/$be"; echo "rc=$? ($be)"; done; } >"$OUT/mission.log" 2>&1
    tail -60 "$OUT/mission.log"
    ;;
  esac
done
# Everything under mission/ (summaries, metrics, bench JSON) as one file.
if [ -d "$OUT/mission" ]; then
  tar czf "$OUT/mission.tgz" -C "$OUT" mission && rm -rf "$OUT/mission"
fi
ls -la "$OUT"
