// mppi/dds/wait_clock.hpp - the time and the wake-ups the lock-step protocol
// waits on. The protocol's waits (for the simulator's clock, for the step's
// odometry, for a command) read time and sleep only through a WaitClock, so
// that a test can run them on a fake clock. SteadyWaitClock is the real one.
//
// The pattern of every wait: read events(), check the condition, then
// wait(seen, seconds): a notify() after events() was read is never lost.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace mppi {
namespace dds {

class WaitClock {
 public:
  virtual ~WaitClock() = default;
  /// Seconds on a monotonic clock.
  virtual double now() = 0;
  /// The number of notify() calls so far.
  virtual std::uint64_t events() const = 0;
  /// Returns after at most `seconds`, or as soon as events() differs from `seen`.
  virtual void wait(std::uint64_t seen, double seconds) = 0;
  /// Something a waiter may be waiting for happened (any thread).
  virtual void notify() = 0;
};

/// std::chrono::steady_clock and a condition variable (events() takes no lock).
class SteadyWaitClock final : public WaitClock {
 public:
  double now() override;
  std::uint64_t events() const override;
  void wait(std::uint64_t seen, double seconds) override;
  void notify() override;

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::atomic<std::uint64_t> events_{0};
};

}  // namespace dds
}  // namespace mppi
