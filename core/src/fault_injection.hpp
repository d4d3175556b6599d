// Fault injection for soak tests (mppi_run --faults SPEC): a Transport
// decorator that corrupts the state stream and the clock, and a schedule the
// executive consults for map-update stalls and plugin exceptions.
//
// SPEC is a comma-separated list of key=value:
//   period=S      mean seconds between faults (default 3)
//   seed=N        fault schedule seed (default 1)
//   kinds=a+b+..  subset of: dropout, late, reorder, duplicate, nan, map_stall, throw, clock_jump
//                 (default: all)
//   length=S      duration of dropout / late / map_stall episodes (default 0.8)
// Faults are drawn from a deterministic generator: a given SPEC and run seed
// give the same faults.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "mppi/transport.hpp"

namespace mppi {

enum class FaultKind : int { kDropout, kLate, kReorder, kDuplicate, kNan, kMapStall, kThrow, kClockJump, kCount };
const char* to_string(FaultKind k);

struct FaultSpec {
  double period = 3.0;
  std::uint64_t seed = 1;
  double length = 0.8;
  std::vector<FaultKind> kinds;
  /// Parses SPEC; false + one-line reason on error.
  static bool parse(const std::string& text, FaultSpec* out, std::string* error);
};

class FaultInjector final : public Transport {
 public:
  FaultInjector(std::shared_ptr<Transport> inner, const FaultSpec& spec, int nx);
  ClockMode clock_mode() const override { return inner_->clock_mode(); }
  void start() override { inner_->start(); }
  double now() const override { return inner_->now() + clock_offset_; }
  StateSample latest_state() override;
  bool poll_goal(std::array<double, 3>* g) override { return inner_->poll_goal(g); }
  void send_command(const CommandOut& c) override {
    // Commands carry the controller's (jumped) clock: give the inner transport
    // its own clock back, as advance_to does, or each jump delays every later
    // command by the jump (model_sim applies a command at its stamp).
    CommandOut inner = c;
    inner.time -= clock_offset_;
    inner_->send_command(inner);
  }
  void advance_to(double t) override;
  void report(const IterationReport& r) override { inner_->report(r); }
  bool finished(std::string* reason) const override { return inner_->finished(reason); }
  void stop() override { inner_->stop(); }
  std::vector<Metric> metrics() const override;
  const float* true_state() const override { return inner_->true_state(); }

  /// Consulted by the executive once per cycle.
  bool map_stalled() const { return active_ == FaultKind::kMapStall; }
  /// True once when a plugin exception is due (the executive throws it inside the cycle).
  bool take_throw();

 private:
  void schedule(double t);
  std::shared_ptr<Transport> inner_;
  FaultSpec spec_;
  int nx_;
  std::mt19937_64 rng_;
  double next_fault_ = 0, fault_end_ = 0, clock_offset_ = 0;
  FaultKind active_ = FaultKind::kCount;
  bool throw_pending_ = false;
  std::vector<float> held_, nan_, history_;  // preallocated
  double held_time_ = 0, history_time_ = 0;
  std::array<std::uint64_t, static_cast<int>(FaultKind::kCount)> counts_{};
};

}  // namespace mppi
