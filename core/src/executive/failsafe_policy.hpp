// failsafe_policy.hpp - when the loop holds the failsafe and what it sends.
//
// Engaged while no valid state is held (StateGate); a cycle whose plugins
// threw also sends the failsafe command, for that cycle only. The command is
// the dynamics' (Dynamics::failsafe_control() for its own modes, its nominal
// input for `nominal`); `stop` sends nothing. Transitions are pushed to the
// writer ring as events. No allocation after construction. Internal to mppi_core.
#pragma once

#include <cstdint>
#include <vector>

#include "mppi/dynamics.hpp"
#include "mppi/pipeline.hpp"
#include "mppi/transport.hpp"
#include "../loop_records.hpp"

namespace mppi {

class FailsafePolicy {
 public:
  FailsafePolicy(const Dynamics& dyn, int mode, TimingRing& ring) : dyn_(dyn), mode_(mode), ring_(ring), u_(dyn.nu(), 0.f) {}

  /// Updates the state from `have_state`; returns true when it was just
  /// released (the caller restarts the optimizer and the observer).
  bool update(bool have_state, double elapsed, double state_age) {
    const bool want = !have_state;
    bool released = false;
    if (want && !engaged_) {
      ++engagements_;
      push_event(ring_, EventCode::kFailsafeEngaged, elapsed, state_age);
    } else if (!want && engaged_) {
      push_event(ring_, EventCode::kFailsafeReleased, elapsed);
      released = true;
    }
    engaged_ = want;
    return released;
  }
  bool engaged() const { return engaged_; }

  /// One failsafe cycle: sends the failsafe command (unless `stop`). `x` is the
  /// last valid state.
  void send(Transport& tr, double now, const float* x) {
    ++cycles_;
    if (mode_ == LoadedPipeline::kFailsafeStop) return;
    if (mode_ == LoadedPipeline::kFailsafeNominal) dyn_.nominal_control(u_.data());
    else dyn_.failsafe_control(mode_, x, u_.data());
    CommandOut cmd;
    cmd.time = now;
    cmd.u = u_.data();
    cmd.failsafe = true;
    tr.send_command(cmd);
  }

  std::uint64_t engagements() const { return engagements_; }
  std::uint64_t cycles() const { return cycles_; }

 private:
  const Dynamics& dyn_;
  int mode_;
  TimingRing& ring_;
  std::vector<float> u_;
  bool engaged_ = false;
  std::uint64_t engagements_ = 0, cycles_ = 0;
};

}  // namespace mppi
