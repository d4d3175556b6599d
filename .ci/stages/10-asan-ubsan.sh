#!/usr/bin/env bash
# ci-minutes: 35
# Stage 10: AddressSanitizer + UndefinedBehaviorSanitizer build of everything
# but CUDA (GCC), the whole test suite under it (tests labelled no_sanitizer
# excluded, each with its reason next to its label), then LeakSanitizer-clean
# runs of the apps on their example configs (scripts/leakcheck.sh).
# One full build (the only full sanitizer build of the CI): ~ the cost of
# stage 1 without CUDA, x1.5 for the instrumentation.
set -euo pipefail
cd "$(dirname "$0")/../.."
JOBS=${JOBS:-$(nproc)}
B=${ASAN_BUILD_DIR:-build-asan}
t0=$SECONDS
cmake -S . -B "$B" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMPPI_CUDA=OFF \
      -DMPPI_SANITIZE="address;undefined" -DMPPI_FUZZ=OFF >/dev/null
cmake --build "$B" -j "$JOBS"
echo "asan: build $((SECONDS - t0)) s"
# new_delete_type_mismatch=0: Debian's libfastrtps.so.2.9 (not instrumented) frees its own RTPSReader objects
# with a sized delete of the wrong size inside ~RTPSReader(); every DDS test aborts on it otherwise.
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1:new_delete_type_mismatch=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions=$PWD/.ci/lsan.supp:print_suppressions=0
# liboctomap (linked by the map_source_basic plugin library) allocates a tree-type registry in its
# static initialisers and never frees it: every test that loads and unloads the plugin
# would report it, from an unloaded library whose frames no suppression can name. Keep
# it loaded in every test process (harmless for the non-ASan ones: cmake, compilers,
# python); the ASan runtime then need not come first in the library list.
octomap=$(ldd "$B/lib/mppi/plugins/libmppi_map_source_basic.so" 2>/dev/null | awk '/liboctomap\.so/{print $3}')
t1=$SECONDS
LD_PRELOAD=$octomap ASAN_OPTIONS=$ASAN_OPTIONS${octomap:+:verify_asan_link_order=0} \
ctest --test-dir "$B" -j "$JOBS" --output-on-failure --timeout 1200 -LE "no_sanitizer|gpu"
echo "asan: tests $((SECONDS - t1)) s"
scripts/leakcheck.sh "$B"
echo "asan: stage $((SECONDS - t0)) s"
