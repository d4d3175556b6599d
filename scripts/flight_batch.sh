#!/bin/bash
# Table II + Table III batch for a many-core machine: every trial is its own
# mppi_run process (threads=1), run N at a time, so the finished ones survive a
# time limit (LIMIT_S: deadline for the whole batch; trials still running get SIGINT and
# write their summary). EXTRA (env) is appended to every call, e.g.
# EXTRA='--set controller.rollouts=512'. SEEDS (env, default "1 2 3 4 5") are Table II's seeds;
# TABLE3=0 leaves Table III out. A trial with a finished summary.json is not run again.
# Usage: scripts/flight_batch.sh BIN OUTDIR JOBS [LIMIT_S]
# (docs/results.md gives the exact call.)
BIN=$1; OUT=$2; JOBS=${3:-16}; LIMIT=${4:-220}
mkdir -p "$OUT"
jobs_file=$(mktemp)
# Seed-major order: a batch cut short by LIMIT_S has as many seeds of every scenario.
for s in ${SEEDS:-1 2 3 4 5}; do
  for sc in 2d_foc 2d_poc 3d_foc 3d_poc; do
    echo "tableII_${sc}_s$s config/forest_${sc}.yaml --seed $s" >> "$jobs_file"
  done
done
G1="--set mission.goals=[[23,38,1.5]] --set reference.params.land=false --set mission.timeout=150"
for s in $([ "${TABLE3:-1}" = 0 ] || echo 1 2 3); do
  for T in 75 100 125; do
    echo "tableIII_T${T}_s$s config/forest_3d_poc.yaml --seed $s --set controller.horizon=$T --set controller.nu=1000 $G1" >> "$jobs_file"
  done
  for nu in 300 500 800; do
    echo "tableIII_nu${nu}_s$s config/forest_3d_poc.yaml --seed $s --set controller.horizon=150 --set controller.nu=$nu $G1" >> "$jobs_file"
  done
done
export BIN OUT
DEADLINE=$(( $(date +%s) + LIMIT ))
run_one() {
  name=$1; shift
  if [ -f "$OUT/$name/summary.json" ] && ! grep -q '"stop_reason": "signal"' "$OUT/$name/summary.json"; then
    echo "$name done already"; return
  fi
  left=$(( DEADLINE - $(date +%s) ))
  if [ "$left" -lt 10 ]; then echo "$name skipped (deadline)"; return; fi
  t0=$(date +%s.%N)
  timeout --signal=INT "$left" "$BIN" "$@" $EXTRA --no-plots -q --set controller.threads=1 -o "$OUT/$name" > "$OUT/$name.log" 2>&1
  rc=$?
  echo "$name rc=$rc wall_s=$(awk "BEGIN{print $(date +%s.%N) - $t0}")"
}
export -f run_one; export LIMIT DEADLINE EXTRA
# Table II first (longest), then Table III.
xargs -P "$JOBS" -L 1 bash -c 'run_one "$@"' _ < "$jobs_file"
rm -f "$jobs_file"
