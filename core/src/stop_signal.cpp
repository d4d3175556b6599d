// The process-wide stop request of mppi/interruptible_sleep.hpp.
#include <atomic>

#include "mppi/interruptible_sleep.hpp"

namespace mppi {

namespace {
std::atomic<bool> g_stop_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");
}  // namespace

bool stop_requested() { return g_stop_requested.load(std::memory_order_relaxed); }
void set_stop_requested(bool on) { g_stop_requested.store(on, std::memory_order_relaxed); }

}  // namespace mppi
