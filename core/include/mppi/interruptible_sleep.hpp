// Sleeping until a time point in short slices, so that a stop flag (set by a
// signal handler) ends the wait within a slice whatever the period is.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>

namespace mppi {

/// Sleeps until `until` or until `stop` is set, checking it every `slice`.
/// Returns false when it returned because of `stop`.
template <class Clock, class Duration>
bool sleep_until_or_stop(const std::chrono::time_point<Clock, Duration>& until, const std::atomic<bool>& stop,
                         std::chrono::milliseconds slice = std::chrono::milliseconds(50)) {
  for (;;) {
    if (stop.load(std::memory_order_relaxed)) return false;
    const auto now = Clock::now();
    if (now >= until) return true;
    const auto left = until - now;
    std::this_thread::sleep_for(std::min<typename Clock::duration>(left, std::chrono::duration_cast<typename Clock::duration>(slice)));
  }
}

}  // namespace mppi

namespace mppi {

/// Process-wide stop request: set by the executive's SIGINT/SIGTERM handler
/// (async-signal-safe), cleared when a run that handles signals starts.
/// Blocking waits outside the executive's loop (the DDS lock-step waits, a
/// transport's start-up wait) poll it, so that a signal always ends them.
bool stop_requested();
void set_stop_requested(bool on);

}  // namespace mppi
