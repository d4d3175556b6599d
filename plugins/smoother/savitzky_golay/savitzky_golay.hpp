// Savitzky-Golay smoothing of a control sequence, per control channel.
//   mode mirror : the edges are reflected about the end samples, exactly like
//                 scipy.signal.savgol_filter(x, window, order, mode='mirror')
//                 (scipy.ndimage 'mirror': d c b | a b c d | c b a).
//   mode history: the left edge is padded with the last executed controls
//                 (most recent next to u_0; mirror where fewer are known),
//                 the right edge mirrored.
// Coefficients: least-squares fit of a polynomial of degree `order` over the
// window, evaluated at its centre (the same as scipy.signal.savgol_coeffs).
#pragma once

#include <memory>
#include <vector>

#include "mppi/smoother.hpp"

namespace mppi::plugins {

/// Smoothing coefficients of a centred window (window odd, order < window).
std::vector<double> savgol_coefficients(int window, int order);

class SavitzkyGolaySmoother : public Smoother {
 public:
  void smooth(float* u, int horizon, int nu, const float* history, int history_len) const override;
  int history_length() const override { return mode_ == "history" ? window_ / 2 : 0; }

  /// Direct configuration (tests, embedding): validates like the YAML path
  /// and prepares for sequences of up to `horizon` steps. Throws PluginError.
  void configure(int window, int order, const std::string& mode, int horizon);
  const std::vector<double>& coefficients() const { return coeffs_; }
#ifdef MPPI_PLUGIN_HAS_CUDA
  SmootherCuda* cuda() override;  // savgol_cuda.cu
#endif

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  void prepare(int horizon);
  int window_ = 51;
  int order_ = 3;
  std::string mode_ = "mirror";
  std::vector<double> coeffs_;
  int max_horizon_ = 0;
  mutable std::vector<double> pad_;  // window/2 + horizon + window/2, one channel
  friend class SavgolCuda;
  std::unique_ptr<SmootherCuda> cuda_;  // GPU half (savgol_cuda.cu), made on first use
};

class NoSmoother : public Smoother {
 public:
  void smooth(float*, int, int, const float*, int) const override {}
#ifdef MPPI_PLUGIN_HAS_CUDA
  SmootherCuda* cuda() override;  // savgol_cuda.cu

 private:
  std::unique_ptr<SmootherCuda> cuda_;
#endif
};

}  // namespace mppi::plugins
