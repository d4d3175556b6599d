// nominal_sequence.hpp - the nominal control sequence of an optimizer and its
// bookkeeping (reset to the tail-init value, shift with the tail
// re-initialised, the executed controls the smoother reads), shared by the CPU
// and CUDA backends (internal to mppi_core). The CUDA backend keeps this as
// the host mirror of its device sequence; its shift kernel applies the same
// rules on the device.
#pragma once

#include <vector>

#include "mppi/settings.hpp"

namespace mppi {

class NominalSequence {
 public:
  /// `nominal`: the dynamics' nominal input (nu values); `history_capacity`:
  /// executed controls kept for the smoother (Smoother::history_length(), 0: none).
  NominalSequence(int horizon, int nu, TailInit tail, std::vector<float> nominal, int history_capacity);

  /// u = u_init (T x nu) when given, else the tail-init value at every step
  /// (zero for TailInit::kZero, the nominal input otherwise); clears the
  /// history; the command becomes u_0.
  void reset(const float* u_init);
  /// Records the command as executed (appended to the history; at capacity
  /// the oldest entry is dropped), moves u_{t+1} to u_t and re-initialises
  /// u_{T-1} (init_tail()). The command itself is left as it is.
  void shift();
  /// Copies u_0 into the command (after an update).
  void publish();
  /// u_{T-1} after a shift: zero (kZero), the nominal input (kNominal), or
  /// left as it was (kRepeat: the old last control).
  void init_tail(float* last) const;

  /// The sequence, T x nu, contiguous per step.
  float* controls() { return u_.data(); }
  const float* controls() const { return u_.data(); }
  /// The command: u_0 as of the last publish() or reset() (nu values).
  const float* command() const { return command_.data(); }
  /// The executed controls, oldest first (history_capacity() x nu; the first
  /// history_length() valid); never null.
  const float* history() const { return history_.data(); }
  int history_length() const { return history_len_; }
  int history_capacity() const { return capacity_; }
  const float* nominal() const { return nominal_.data(); }
  TailInit tail() const { return tail_; }
  int horizon() const { return T_; }
  int nu() const { return nu_; }

 private:
  int T_ = 0, nu_ = 0;
  TailInit tail_ = TailInit::kNominal;
  std::vector<float> nominal_;
  std::vector<float> u_, command_;
  std::vector<float> history_;
  int capacity_ = 0;
  int history_len_ = 0;
};

}  // namespace mppi
