// wait_clock.cpp - see mppi/dds/wait_clock.hpp.
#include "mppi/dds/wait_clock.hpp"

#include <chrono>

namespace mppi {
namespace dds {

double SteadyWaitClock::now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::uint64_t SteadyWaitClock::events() const { return events_.load(std::memory_order_acquire); }

void SteadyWaitClock::wait(std::uint64_t seen, double seconds) {
  if (!(seconds > 0)) return;
  if (seconds > 3600.0) seconds = 3600.0;
  std::unique_lock<std::mutex> lk(mu_);
  cv_.wait_for(lk, std::chrono::duration<double>(seconds), [&] { return events_.load() != seen; });
}

void SteadyWaitClock::notify() {
  {
    // Under the mutex: a waiter between its check and its sleep cannot miss it.
    std::lock_guard<std::mutex> lk(mu_);
    events_.fetch_add(1, std::memory_order_acq_rel);
  }
  cv_.notify_all();
}

}  // namespace dds
}  // namespace mppi
