// mppi/smoother.hpp - smoothing of the updated control sequence.
//
// Applied once per iteration after the weighted update and before u_0 is
// sent (Algorithm 1 of the paper: Savitzky-Golay, window 51, order 3).
#pragma once

#include "mppi/cuda.hpp"
#include "mppi/plugin.hpp"

namespace mppi {

class Smoother : public Plugin {
 public:
  PluginKind kind() const final { return PluginKind::kSmoother; }

  /// Hot path. Smooth u (horizon x nu, u[t * nu + j]) in place. `history`
  /// holds the last `history_len` executed controls (oldest first, same
  /// layout), for edge modes that pad with the past.
  virtual void smooth(float* u, int horizon, int nu, const float* history,
                      int history_len) const = 0;

  /// How many past controls the smoother wants to see (0 if none).
  virtual int history_length() const { return 0; }

  virtual SmootherCuda* cuda() { return nullptr; }
  bool has_cuda() const override { return const_cast<Smoother*>(this)->cuda() != nullptr; }
};

}  // namespace mppi
