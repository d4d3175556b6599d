#!/usr/bin/env bash
# mppi_bench with every parameterisation (and optionally every sampler) on
# the paper's problem (quadrotor, config/forest_3d_poc.yaml, K = 2700,
# T = 150), on the CPU backend, or on the one named by BACKEND (cpu, cuda, auto).
#   scripts/bench_parameterizations.sh [BUILD_DIR] [THREADS] [ITERATIONS] [PARAMETERIZATIONS...]
# BUILD_DIR defaults to build, THREADS to 2, ITERATIONS to 100 (10 % of them
# more as warm-up); PARAMETERIZATIONS to: none direct smooth spline-linear
# spline-cubic (mppi_bench --parameterization; the spline with KNOTS knots,
# default 8). SAMPLERS (environment, e.g. "gaussian colored nln mixture")
# repeats the list with each mppi_bench --sampler preset. Prints mppi_bench's
# table for each and writes its JSON to
# ${BENCH_OUT:-out/bench_parameterizations}/<sampler>_<parameterization>.json.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
THREADS=${2:-2}
ITER=${3:-100}
shift $(( $# > 3 ? 3 : $# ))
PARS=("$@")
[[ ${#PARS[@]} -gt 0 ]] || PARS=(none direct smooth spline-linear spline-cubic)
read -r -a SAMPLER_LIST <<< "${SAMPLERS:-config}"
OUT=${BENCH_OUT:-out/bench_parameterizations}
mkdir -p "$OUT"
BIN=$BUILD/bin/mppi_bench
[[ -x $BIN ]] || { echo "bench_parameterizations: $BIN not found: build mppi_bench and the plugins first" >&2; exit 2; }

for s in "${SAMPLER_LIST[@]}"; do
  sampler_args=()
  [[ $s == config ]] || sampler_args=(--sampler "$s")
  for p in "${PARS[@]}"; do
    echo "== sampler $s, parameterization $p"
    "$BIN" config/forest_3d_poc.yaml --backend "${BACKEND:-cpu}" --rollouts 2700 --horizon 150 --threads "$THREADS" \
      --iterations "$ITER" --warmup $(( ITER / 10 + 1 )) --json "$OUT/${s}_${p}.json" \
      --parameterization "$p" --knots "${KNOTS:-8}" "${sampler_args[@]}"
  done
done
