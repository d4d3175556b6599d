#!/usr/bin/env bash
# Leak check of the apps on their example configs.
#   scripts/leakcheck.sh [BUILD_DIR]        (default build-asan)
# A build made with -DMPPI_SANITIZE=address;undefined is checked by LeakSanitizer
# (it runs at each exit); any other build is run under valgrind --leak-check=full
# (definite and indirect leaks and invalid accesses are errors). Exit status 1
# on the first finding, with the tool's report on stderr. Outputs in
# ${LEAKCHECK_OUT:-out/leakcheck}, emptied first (each check writes a fresh run
# folder there, and mppi_run refuses a folder holding an earlier run).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
BUILD=${1:-build-asan}
OUT=${LEAKCHECK_OUT:-$ROOT/out/leakcheck}
BIN=$BUILD/bin
[[ -x $BIN/mppi_run ]] || { echo "leakcheck: $BIN/mppi_run not found: build the apps first (cmake --build $BUILD)" >&2; exit 2; }
rm -rf "$OUT"
mkdir -p "$OUT"

RUNNER=()
if grep -q '^MPPI_SANITIZE:STRING=.*address' "$BUILD/CMakeCache.txt" 2>/dev/null; then
  MODE=lsan
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:exitcode=23:strict_string_checks=1
  export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  export LSAN_OPTIONS=suppressions=$ROOT/.ci/lsan.supp:print_suppressions=0
elif command -v valgrind >/dev/null; then
  MODE=valgrind
  RUNNER=(valgrind -q --keep-debuginfo=yes --leak-check=full --show-leak-kinds=definite,indirect --errors-for-leak-kinds=definite,indirect
          --error-exitcode=23 --suppressions=$ROOT/.ci/valgrind.supp)
else
  echo "leakcheck: $BUILD is not an ASan build and valgrind is not installed: configure with -DMPPI_SANITIZE='address;undefined'" >&2
  exit 2
fi
# liboctomap (linked by the map_source_basic plugin library) allocates a tree-type registry in its
# static initialisers and never frees it: reported as lost once the plugin unloads it,
# and an unloaded library's frames cannot be symbolised to suppress them. Keep it
# loaded for the whole process (its registry then stays reachable); the suppressions
# in .ci/lsan.supp / .ci/valgrind.supp cover the case where this finds no liboctomap.
octomap=$(ldd "$BUILD/lib/mppi/plugins/libmppi_map_source_basic.so" 2>/dev/null | awk '/liboctomap\.so/{print $3}')
if [[ -n $octomap ]]; then
  if [[ $MODE == lsan ]]; then
    # The ASan runtime must come first in the initial library list.
    asan_rt=$(ldd "$BIN/mppi_run" | awk '/libasan\.so/{print $3}')
    export LD_PRELOAD="${asan_rt:+$asan_rt }$octomap"
  else
    export LD_PRELOAD=$octomap
  fi
fi
echo "leakcheck: $MODE on $BUILD${octomap:+ (liboctomap kept loaded)}"

fail=0
EXPECT_FAIL=0
check_fails() { EXPECT_FAIL=1; check "$@"; EXPECT_FAIL=0; }  # an error path: must exit non-zero, cleanly
check() {  # name, command...
  local name=$1; shift
  local log=$OUT/$name.log
  local t0=$SECONDS rc=0
  "${RUNNER[@]}" "$@" >"$log" 2>&1 || rc=$?
  if ((rc == 23)) || grep -qE 'ERROR: (LeakSanitizer|AddressSanitizer)|runtime error:|definitely lost: [1-9]|indirectly lost: [1-9]|^==[0-9]+== [A-Z][a-z]' "$log"; then
    echo "leakcheck: FAIL $name (finding, see $log)"; { grep -E "ERROR|runtime error|lost:|uninitialised|Invalid|at 0x|by 0x" "$log" | head -40 >&2 || true; }; fail=1
  elif ((EXPECT_FAIL && rc == 0)); then
    echo "leakcheck: FAIL $name (exit 0 on an error path, see $log)"; fail=1
  elif ((!EXPECT_FAIL && rc != 0)); then
    echo "leakcheck: FAIL $name (exit $rc, see $log)"; tail -5 "$log" >&2 || true; fail=1
  else
    echo "leakcheck: ok   $name ($((SECONDS - t0)) s)"
  fi
}

check plugins_list      "$BIN/mppi_plugins" list
check plugins_describe  "$BIN/mppi_plugins" describe quadrotor
check plugins_describe_controller "$BIN/mppi_plugins" describe controller
check_fails plugins_unknown_name "$BIN/mppi_plugins" describe no_such_plugin
check run_double_integrator "$BIN/mppi_run" config/double_integrator.yaml -q --no-plots -o "$OUT/double_integrator"
check run_faults        "$BIN/mppi_run" config/double_integrator.yaml -q --no-plots -o "$OUT/faults" \
                        --duration 20 --set mission.timeout=30 --faults period=1,seed=3
check run_forest        "$BIN/mppi_run" config/forest_2d_foc.yaml -q --no-plots -o "$OUT/forest" \
                        --duration 1 --set controller.rollouts=256 --set controller.horizon=60
check_fails run_bad_config "$BIN/mppi_run" "$ROOT/tests/fuzz/corpus/config/out_of_range.yaml" --check
check_fails run_plugin_init_error "$BIN/mppi_run" config/forest_2d_foc.yaml -q --no-plots -o "$OUT/forest_bad" \
                        --set controller.horizon=40
if [[ -x $BIN/mppi_bench ]]; then
  check bench_short     "$BIN/mppi_bench" config/bench_double_integrator.yaml --iterations 20 --warmup 2 \
                        --json "$OUT/bench.json"
fi
exit $fail
