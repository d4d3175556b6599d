#!/usr/bin/env bash
# mppi_bench with every sampler plugin on the paper's problem (quadrotor,
# config/forest_3d_poc.yaml, K = 2700, T = 150), on the CPU backend, or on
# the one named by BACKEND (cpu, cuda, auto).
#   scripts/bench_samplers.sh [BUILD_DIR] [THREADS] [ITERATIONS] [SAMPLERS...]
# BUILD_DIR defaults to build, THREADS to 1, ITERATIONS to 100 (10 % of them
# more as warm-up); SAMPLERS to: gaussian colored nln mixture. Prints
# mppi_bench's table for each and writes its JSON to
# ${BENCH_OUT:-out/bench_samplers}/<sampler>.json.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
THREADS=${2:-1}
ITER=${3:-100}
shift $(( $# > 3 ? 3 : $# ))
SAMPLERS=("$@")
[[ ${#SAMPLERS[@]} -gt 0 ]] || SAMPLERS=(gaussian colored nln mixture)
OUT=${BENCH_OUT:-out/bench_samplers}
mkdir -p "$OUT"
BIN=$BUILD/bin/mppi_bench
[[ -x $BIN ]] || { echo "bench_samplers: $BIN not found: build mppi_bench and the plugins first" >&2; exit 2; }

# The sampler settings: the config's sigma [0.5, 0.01, 0.01, 0.005] where the
# sampler takes it; nln with a third of it (its log-normal factor's rms is 3.2
# with the published log_variance 0.1); mixture with 5 % of the rollouts around
# the hover thrust (m g = 7.024 N) at half the noise.
args_for() {
  case $1 in
    gaussian) ;;
    colored) echo "--set sampler.plugin=colored --set sampler.params.exponents=[1,1,1,1]" ;;
    nln) echo "--set sampler.plugin=nln --set sampler.params.sigma=[0.156,0.0031,0.0031,0.00156]" ;;
    mixture) echo "--set sampler.plugin=mixture --set sampler.params.shares=[0.05]" \
                  "--set sampler.params.modes=[absolute] --set sampler.params.means=[[7.024,0,0,0]]" \
                  "--set sampler.params.sigma_scales=[0.5]" ;;
    *) echo "bench_samplers: unknown sampler '$1' (gaussian, colored, nln, mixture)" >&2; exit 2 ;;
  esac
}

for s in "${SAMPLERS[@]}"; do
  extra=$(args_for "$s")
  echo "== sampler $s"
  # shellcheck disable=SC2086
  "$BIN" config/forest_3d_poc.yaml --backend "${BACKEND:-cpu}" --rollouts 2700 --horizon 150 --threads "$THREADS" \
    --iterations "$ITER" --warmup $(( ITER / 10 + 1 )) --json "$OUT/$s.json" $extra
done
