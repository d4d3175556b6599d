#!/usr/bin/env bash
# Command-delay compensation under the ground simulator (docs/results.md, "Command delay").
#
# The diff-drive forest (config/ground_diff_drive_forest.yaml) in three cases, SEEDS trials each
# (seeds 1..SEEDS, JOBS at a time), CPU backend:
#   none         the plant applies each command at once (ground_sim delay 0), the model has none
#   ignored      the plant applies each command DELAY s late, the model has no delay
#   compensated  the plant applies each command DELAY s late, the model's command_delay is DELAY
# Then one Markdown row per case (scripts/ground_trials_table.py).
#
# Usage: BIN=build/bin/mppi_run OUT=/tmp/delay SEEDS=4 JOBS=2 DELAY=0.25 scripts/eval_command_delay.sh
set -euo pipefail
BIN=${BIN:-build/bin/mppi_run}
OUT=${OUT:-/tmp/delay_eval}
SEEDS=${SEEDS:-4}
JOBS=${JOBS:-2}
DELAY=${DELAY:-0.25}
CONFIG=${CONFIG:-config/ground_diff_drive_forest.yaml}
mkdir -p "$OUT"
run_case() {  # name plant_delay model_delay
  "$BIN" "$CONFIG" --trials "$SEEDS" --jobs "$JOBS" --seed 1 --no-plots --backend cpu --force \
    --set transport.params.delay="$2" --set dynamics.params.command_delay="$3" --output "$OUT/$1" -q \
    > "$OUT/$1.log" 2>&1
}
run_case none 0 0
run_case ignored "$DELAY" 0
run_case compensated "$DELAY" "$DELAY"
"$(dirname "$0")/ground_trials_table.py" \
  --metrics time_s,path_length_m,path_error_rms_m,path_error_max_m,min_clearance_m,yaw_accel_rms_radps2,jerk_rms_mps3 \
  "no delay=$OUT/none" "delay $DELAY s, ignored=$OUT/ignored" "delay $DELAY s, compensated=$OUT/compensated"
