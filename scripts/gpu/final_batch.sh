#!/bin/bash
# Mission batches on the GPU machine (built here by scripts/gpu/snapshot_build.sh, carried with build-gpu and .gpu):
#   1. the full 3D partially observable mission with backend cuda, and the same seed on cpu
#   2. Table II: N trials of each of the four scenarios with backend cuda, all four scenarios at once
# Writes $OUT/final.log and $OUT/results.tgz (summaries and trial tables; one trajectory for the figures).
#   bash scripts/gpu/final_batch.sh [N=20] [time budget per scenario in s, default 240]
set -u
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
OUT=${OUT:-$ROOT/out/gpu-final}
N=${1:-20}
BUDGET=${2:-240}
mkdir -p "$OUT/w"
export LD_LIBRARY_PATH="$ROOT/.gpu/lib:$ROOT/build-gpu/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export MPPI_PLUGIN_PATH="$ROOT/build-gpu/lib/mppi/plugins"
B="$ROOT/build-gpu/bin"
cd "$ROOT"
{
  nvidia-smi -L; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader; nproc
  echo "== mission (cuda)"
  /usr/bin/time -f "wall %e s" timeout "$BUDGET" "$B/mppi_run" config/forest_3d_poc.yaml --backend cuda --no-plots \
      --output "$OUT/w/mission_cuda" 2>&1 | grep -v "^\[mppi info\]"
  echo "== table II (cuda), $N trials each, 4 scenarios at once"
  for s in 2d_foc 2d_poc 3d_foc 3d_poc; do
    ( timeout "$BUDGET" "$B/mppi_run" "config/forest_$s.yaml" --backend cuda --trials "$N" --jobs 4 --seed 1 \
        --no-plots --output "$OUT/w/table2_$s" > "$OUT/w/table2_$s.log" 2>&1; echo "rc=$?" >> "$OUT/w/table2_$s.log" ) &
  done
  wait
  for s in 2d_foc 2d_poc 3d_foc 3d_poc; do echo "-- $s"; tail -14 "$OUT/w/table2_$s.log"; done
} > "$OUT/final.log" 2>&1
cd "$OUT/w" && tar czf "$OUT/results.tgz" --exclude='trial_*/trajectory.csv' --exclude='trial_*/timing.csv' \
    --exclude='*/maps/map_0*' . 2>/dev/null
cd "$OUT" && rm -rf "$OUT/w"  # only the archive comes back
ls -la "$OUT" | head
