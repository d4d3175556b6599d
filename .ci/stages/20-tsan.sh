#!/usr/bin/env bash
# ci-minutes: 12
# Stage 20: ThreadSanitizer build of only what the multi-threaded tests need,
# and those tests: the executive (control loop, trial runner, fault
# injection), the CPU backend (its std::thread pool and the optimizer with
# threads > 1) and the DDS transport (Fast DDS reception threads, the I/O
# thread, the lock-free hand-offs, the failsafe over DDS). No OpenMP anywhere
# (PITFALLS: libgomp gives false TSan reports): the CPU backend has its own
# std::thread pool. Fast DDS itself is not instrumented: .ci/tsan.supp says
# what is suppressed inside it and why.
# Builds mppi_core, the plugins and 3-5 test executables: no apps, no other tests.
set -euo pipefail
cd "$(dirname "$0")/../.."
JOBS=${JOBS:-$(nproc)}
B=${TSAN_BUILD_DIR:-build-tsan}
t0=$SECONDS
cmake -S . -B "$B" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMPPI_CUDA=OFF -DMPPI_SANITIZE=thread \
      -DMPPI_FUZZ=OFF >/dev/null
all_targets=$(ninja -C "$B" -t targets all)
tests=()
for t in test_executive test_thread_pool test_optimizer test_dds_transport test_dds_failsafe test_run_observer; do
  grep -q "^$t:" <<<"$all_targets" && tests+=("$t")
done
# Every plugin the registry may load from the build tree.
plugins=$(sed -n 's#^\(lib/mppi/plugins/[^:]*\.so\):.*#\1#p' <<<"$all_targets")
cmake --build "$B" -j "$JOBS" --target "${tests[@]}" -- $plugins
echo "tsan: build $((SECONDS - t0)) s (${tests[*]})"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:history_size=4:suppressions=$PWD/.ci/tsan.supp"
fail=0
for t in "${tests[@]}"; do
  t1=$SECONDS
  # The tests' working directory under ctest is the build tree.
  if (cd "$B" && "tests/$t" --gtest_brief=1) >"$B/$t.tsan.log" 2>&1; then
    echo "tsan: ok   $t ($((SECONDS - t1)) s)"
  else
    echo "tsan: FAIL $t"; grep -A40 -m1 'WARNING: ThreadSanitizer\|FAILED\|Failure' "$B/$t.tsan.log" | head -80; fail=1
  fi
done
echo "tsan: stage $((SECONDS - t0)) s"
exit $fail
