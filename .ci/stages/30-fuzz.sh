#!/usr/bin/env bash
# ci-minutes: 10
# Stage 30: a clang build of only the libFuzzer targets (MPPI_FUZZ=ON; each
# compiles the parser it fuzzes with coverage + ASan + UBSan), then a bounded
# session of each on a copy of its seed corpus tests/fuzz/corpus/<name>/:
#   fuzz_config   YAML pipeline loader and parameter validation  (corpus/config)
#   fuzz_manifest the registry's ELF manifest reader              (corpus/manifest)
#   fuzz_grid     the MPPIGRID map file reader                    (corpus/grid)
#   fuzz_octomap  the OctoMap .bt reader (stream check, liboctomap) (corpus/octomap)
#   fuzz_dds      DDS sample payloads -> deserialize -> validation (corpus/dds; with Fast DDS)
#   fuzz_run_manifest mppi_run's run.yaml reader + the loader on its config (corpus/run_manifest)
#   fuzz_px4      px4_msgs payloads -> deserialize -> PX4 frames, Offboard logic (corpus/px4; with Fast DDS)
# FUZZ_SECONDS (default 60) per target. A crash, leak, sanitizer report or
# timeout fails the stage; the reproducer is kept in $B/fuzz-artifacts/ (fix
# it, then commit the input into the target's corpus: the *_corpus ctest of
# every build replays it from then on).
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
JOBS=${JOBS:-$(nproc)}
B=${FUZZ_BUILD_DIR:-build-fuzz}
SECS=${FUZZ_SECONDS:-60}
command -v clang++ >/dev/null || { echo "fuzz: clang++ not found (Debian: clang): stage needs it" >&2; exit 1; }
t0=$SECONDS
cmake -S . -B "$B" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMPPI_CUDA=OFF -DMPPI_FUZZ=ON \
      -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DMPPI_SANITIZE= >/dev/null
targets=$(ninja -C "$B" -t targets all | sed -n 's#^tests/fuzz/\(fuzz_[a-z0-9_]*\): CXX_EXECUTABLE.*#\1#p' | grep -v '_replay$' | sort -u)
[[ -n $targets ]] || { echo "fuzz: no fuzz targets configured in $B" >&2; exit 1; }
cmake --build "$B" -j "$JOBS" --target $targets
echo "fuzz: build $((SECONDS - t0)) s ($(echo $targets))"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
mkdir -p "$B/fuzz-artifacts"
fail=0
for t in $targets; do
  name=${t#fuzz_}
  seeds=$ROOT/tests/fuzz/corpus/$name
  [[ -d $seeds ]] || { echo "fuzz: FAIL $t has no seed corpus $seeds"; fail=1; continue; }
  work=$B/fuzz-work/$name
  rm -rf "$work"; mkdir -p "$work"; cp -r "$seeds"/. "$work"/
  log=$B/fuzz-artifacts/$t.log
  # The longest input worth trying (the MAX_LEN of the target's mppi_add_fuzzer call).
  case $name in config|dds) max_len=2048 ;; manifest) max_len=8192 ;; *) max_len=4096 ;; esac
  if "$B/tests/fuzz/$t" -max_total_time="$SECS" -seed=1 -timeout=10 -rss_limit_mb=2048 -max_len=$max_len \
        -print_final_stats=1 -artifact_prefix="$B/fuzz-artifacts/$t-" "$work" >"$log" 2>&1; then
    echo "fuzz: ok   $t: $(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$') inputs in ${SECS} s, $(grep -oE 'cov: [0-9]+ ft: [0-9]+' "$log" | tail -1)"
  else
    echo "fuzz: FAIL $t (see $log; reproducer in $B/fuzz-artifacts/)"; grep -A30 -m1 'ERROR\|runtime error\|deadly signal' "$log" | head -50
    fail=1
  fi
done
echo "fuzz: stage $((SECONDS - t0)) s"
exit $fail
