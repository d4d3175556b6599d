// state_gate.hpp - which state samples the control loop uses.
//
// A fresh sample is used when it is finite and not older than the last one
// used; an older one counts as out of order, a repeat of the last stamp as a
// duplicate, a non-finite one as rejected. The state is valid while the last
// used sample is at most controller.state_timeout old. The used state is
// normalised by the dynamics. No allocation after construction.
// Internal to mppi_core.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <vector>

#include "mppi/dynamics.hpp"
#include "mppi/transport.hpp"

namespace mppi {

class StateGate {
 public:
  StateGate(const Dynamics& dyn, double timeout) : dyn_(dyn), timeout_(timeout), x_(dyn.nx(), 0.f) {}

  /// The start of the run on the transport's clock: no state is older than it.
  void start(double t_start) { t_start_ = last_time_ = t_start; }

  /// Takes the transport's latest sample; true when a valid state is held at `now`.
  bool accept(const StateSample& s, double now) {
    if (s.x == nullptr) return false;
    if (s.fresh && s.time < last_time_) {
      ++out_of_order_;  // older than what we already used: drop
    } else if (s.fresh && s.time == last_time_ && last_time_ > t_start_) {
      ++duplicates_;
    } else if (s.fresh) {
      if (finite(s.x, static_cast<int>(x_.size()))) {
        std::copy(s.x, s.x + x_.size(), x_.begin());
        dyn_.normalize_state(x_.data());
        last_time_ = s.time;
      } else {
        ++rejected_;
      }
    }
    return (now - last_time_) <= timeout_;
  }

  const float* state() const { return x_.data(); }
  double last_time() const { return last_time_; }
  std::uint64_t rejected() const { return rejected_; }
  std::uint64_t out_of_order() const { return out_of_order_; }
  std::uint64_t duplicates() const { return duplicates_; }

 private:
  static bool finite(const float* x, int n) {
    for (int i = 0; i < n; ++i) {
      std::uint32_t bits;
      std::memcpy(&bits, &x[i], 4);
      if ((bits & 0x7f800000u) == 0x7f800000u) return false;  // inf or NaN, immune to -ffast-math
    }
    return true;
  }
  const Dynamics& dyn_;
  double timeout_;
  std::vector<float> x_;
  double t_start_ = 0.0, last_time_ = -1e9;
  std::uint64_t rejected_ = 0, out_of_order_ = 0, duplicates_ = 0;
};

}  // namespace mppi
