#!/bin/bash
# MPPI variants compared on one scenario: each variant is the scenario's config
# with a few --set overrides (the sampler, the parameterisation, the
# temperature), flown through `mppi_run --trials` on the same seeds. Writes
# OUT/<scenario>_<variant>/trial_NNN/ and the markdown table OUT/variants_table.md
# (scripts/variants_table.py: completion, collisions, time, path length, mean
# |du/dt| per control channel, MPPI time per iteration).
# Environment: BIN (mppi_run), OUT, SEEDS (default 20), SEED0 (default 1), JOBS
# (default: cores), SCENARIOS (default "quad ground"), VARIANTS (default: all of
# the scenario's), BACKEND (default cuda),
# EXTRA (appended to every call).
#   quad:   config/forest_3d_poc.yaml (3D partially observable, the paper's main job)
#   ground: config/ground_diff_drive_forest.yaml (the diff-drive forest)
set -u
cd "$(dirname "$0")/.."
BIN=${BIN:-build/bin/mppi_run}
OUT=${OUT:-out/variants}
SEEDS=${SEEDS:-20}
SEED0=${SEED0:-1}
JOBS=${JOBS:-$(nproc)}
BACKEND=${BACKEND:-cuda}
EXTRA=${EXTRA:-}
mkdir -p "$OUT"

config_of() { case $1 in quad) echo config/forest_3d_poc.yaml ;; ground) echo config/ground_diff_drive_forest.yaml ;; esac; }
variants_of() {
  case $1 in
    quad) echo "gaussian colored nln mixture adaptive smooth spline" ;;
    ground) echo "gaussian colored nln mixture adaptive smooth spline" ;;
  esac
}
# The overrides of variant $2 on scenario $1 (sigma: the config's, scaled where the variant's
# noise is larger or is a rate; see docs/results.md, "MPPI variants").
args_of() {
  local sc=$1 v=$2
  case $sc:$v in
    *:gaussian) ;;
    quad:colored) echo "--set sampler.plugin=colored --set sampler.params.exponents=[1,1,1,1]" ;;
    ground:colored) echo "--set sampler.plugin=colored --set sampler.params.exponents=[1,1]" ;;
    quad:nln) echo "--set sampler.plugin=nln --set sampler.params.sigma=[0.156,0.0031,0.0031,0.00156]" ;;
    ground:nln) echo "--set sampler.plugin=nln --set sampler.params.sigma=[0.125,0.28]" ;;
    quad:mixture) echo "--set sampler.plugin=mixture --set sampler.params.shares=[0.05] --set sampler.params.modes=[absolute]" \
                       "--set sampler.params.means=[[7.024,0,0,0]] --set sampler.params.sigma_scales=[0.5]" ;;
    ground:mixture) echo "--set sampler.plugin=mixture --set sampler.params.shares=[0.05] --set sampler.params.modes=[absolute]" \
                         "--set sampler.params.means=[[0,0]] --set sampler.params.sigma_scales=[0.5]" ;;
    quad:adaptive) echo "--set controller.temperature=adaptive --set controller.ess_target=0.01" ;;
    ground:adaptive) echo "--set controller.temperature=adaptive --set controller.ess_target=0.05" ;;
    quad:smooth) echo "--set parameterization.plugin=smooth --set sampler.params.sigma=[5,0.1,0.1,0.05]" ;;
    ground:smooth) echo "--set parameterization.plugin=smooth --set sampler.params.sigma=[4,9]" ;;
    quad:spline) echo "--set parameterization.plugin=spline --set parameterization.params.knots=16" \
                      "--set parameterization.params.interpolation=cubic" ;;
    ground:spline) echo "--set parameterization.plugin=spline --set parameterization.params.knots=12" \
                        "--set parameterization.params.interpolation=cubic" ;;
    *) echo "eval_variants: unknown variant '$v' for '$sc'" >&2; return 1 ;;
  esac
}
for sc in ${SCENARIOS:-quad ground}; do
  cfg=$(config_of "$sc")
  for v in ${VARIANTS:-$(variants_of "$sc")}; do
    name=${sc}_$v
    [ -f "$OUT/$name/trials.json" ] && { echo "$name: done already"; continue; }
    rm -rf "$OUT/$name"
    a=$(args_of "$sc" "$v") || continue
    be=$BACKEND
    echo "$name: $SEEDS trials ($(date -u +%H:%M:%S))"
    # shellcheck disable=SC2086
    "$BIN" "$cfg" --trials "$SEEDS" --jobs "$JOBS" --seed "$SEED0" --no-plots -q --backend "$be" \
      --set controller.threads=1 $a $EXTRA -o "$OUT/$name" >"$OUT/$name.log" 2>&1
    echo "$name: rc=$? ($(date -u +%H:%M:%S))"
  done
done
python3 scripts/variants_table.py "$OUT" >"$OUT/variants_table.md"
cat "$OUT/variants_table.md"
