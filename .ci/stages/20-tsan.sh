#!/usr/bin/env bash
# ThreadSanitizer build; runs the tests that use several threads (label "threads").
set -euo pipefail
cd "$(dirname "$0")/../.."
JOBS=${JOBS:-$(nproc)}
cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMPPI_CUDA=OFF -DMPPI_SANITIZE=thread
cmake --build build-tsan -j "$JOBS"
export TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1
ctest --test-dir build-tsan -j "$JOBS" --output-on-failure --timeout 1200 -L threads -LE "no_sanitizer"
