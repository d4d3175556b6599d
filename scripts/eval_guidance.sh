#!/bin/bash
# Guidance evaluation: random forests (forest plugin, layout: random) at two
# densities, 2D and 3D, with the paper's configs and only the world and the
# reference changed; each case flown with goal_sequence (no guidance) and with
# the guidance provider, on the same seeds (the trial seed also seeds the forest),
# through `mppi_run --trials`. Writes OUT/<case>/trial_NNN/summary.json and the
# markdown table OUT/guidance_table.md (scripts/guidance_table.py).
# Environment: BIN (mppi_run), OUT, SEEDS (trials per case, default 20),
# SEED0 (first seed, default 1), JOBS (trials at a time, default: cores),
# SCENARIOS (default "3d_poc 2d_poc"; also 3d_foc 2d_foc), DENSITIES
# (default "0.0625 0.1"), MODES (default "off on"), EXTRA (appended to every call),
# GUIDANCE_EXTRA (appended to the guidance runs only; default: the settings docs/guidance.md
# recommends with guidance, "Flying dense forests safely": the field of view looks towards the
# carrot, the cost's clearance ring and collision speed; GUIDANCE_EXTRA=" " flies without them),
# LATTICE=1 adds the paper's lattice forest (layout grid) with guidance on; NO_TABLE=1 skips the
# table (several instances writing into one OUT at the same time: scripts/gpu/run_device.sh).
# A case whose trials.json exists is not run again.
# Usage: scripts/eval_guidance.sh   (docs/results.md, "Guidance in random forests", gives the call)
set -u
BIN=${BIN:-build/bin/mppi_run}
OUT=${OUT:-out/guidance_eval}
SEEDS=${SEEDS:-20}
SEED0=${SEED0:-1}
JOBS=${JOBS:-$(nproc)}
SCENARIOS=${SCENARIOS:-"3d_poc 2d_poc"}
DENSITIES=${DENSITIES:-"0.0625 0.1"}
MODES=${MODES:-"off on"}
EXTRA=${EXTRA:-}
GUIDANCE_EXTRA=${GUIDANCE_EXTRA:-"--set map.params.orientation=bearing --set costs.navigation.params.clearance_radius=0.6 \
--set costs.navigation.params.w_clearance=300 --set costs.navigation.params.collision_speed=0.5"}
mkdir -p "$OUT"
run_case() {  # name config args...
  local name=$1 cfg=$2; shift 2
  if [ -f "$OUT/$name/trials.json" ]; then echo "$name: done already"; return; fi
  rm -rf "$OUT/$name"
  echo "$name: $SEEDS trials from seed $SEED0 ($(date -u +%H:%M:%S))"
  "$BIN" "$cfg" --trials "$SEEDS" --jobs "$JOBS" --seed "$SEED0" --no-plots -q \
    --set controller.threads=1 "$@" $EXTRA -o "$OUT/$name" > "$OUT/$name.log" 2>&1
  echo "$name: rc=$? ($(date -u +%H:%M:%S))"
}
for sc in $SCENARIOS; do
  for d in $DENSITIES; do
    for m in $MODES; do
      ref=goal_sequence; more=""
      [ "$m" = on ] && ref=guidance && more=$GUIDANCE_EXTRA
      run_case "${sc}_random_${d}_${m}" "config/forest_${sc}.yaml" \
        --set world.params.layout=random --set world.params.density="$d" --set reference.plugin=$ref $more
    done
  done
  if [ "${LATTICE:-0}" = 1 ]; then
    run_case "${sc}_lattice_on" "config/forest_${sc}.yaml" --set reference.plugin=guidance $GUIDANCE_EXTRA
  fi
done
[ "${NO_TABLE:-0}" = 1 ] && exit 0
python3 "$(dirname "$0")/guidance_table.py" "$OUT" > "$OUT/guidance_table.md"
cat "$OUT/guidance_table.md"
