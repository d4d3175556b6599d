// Spike dynamics plugin, CPU half (see spike_dynamics_cuda.cu for the GPU half).
#include <memory>

#include "mppi/dynamics.hpp"
#include "spike_model.hpp"

namespace mppi_spike {

mppi::DynamicsCuda* make_dynamics_cuda(float amax);  // spike_dynamics_cuda.cu

class SpikeDynamics final : public mppi::Dynamics {
 public:
  SpikeDynamics() {
    state_.elements = {{"px", "m", "world"}, {"py", "m", "world"}, {"vx", "m/s", "world"},
                       {"vy", "m/s", "world"}};
    control_.elements = {{"ax", "m/s^2", "world"}, {"ay", "m/s^2", "world"}};
  }
  ~SpikeDynamics() override { delete cuda_; }
  const mppi::VectorSpec& state_spec() const override { return state_; }
  const mppi::VectorSpec& control_spec() const override { return control_; }
  void step(const mppi::BatchView<const float>& x, const mppi::BatchView<const float>& u, float dt,
            const mppi::BatchView<float>& xn) const override {
    for (int l = 0; l < x.lanes; ++l) {
      float xi[kNx], ui[kNu], xo[kNx];
      for (int i = 0; i < kNx; ++i) xi[i] = x(0, i, l);
      for (int j = 0; j < kNu; ++j) ui[j] = u(0, j, l);
      mppi_spike::step(xi, ui, dt, xo);
      for (int i = 0; i < kNx; ++i) xn(0, i, l) = xo[i];
    }
  }
  void control_bounds(float* lo, float* hi) const override {
    for (int j = 0; j < kNu; ++j) { lo[j] = -amax_; hi[j] = amax_; }
  }
  mppi::DynamicsCuda* cuda() override {
    if (!cuda_) cuda_ = make_dynamics_cuda(static_cast<float>(amax_));
    return cuda_;
  }

 protected:
  void on_declare_parameters(mppi::ParameterDeclarer& p) override {
    p.add("max_acceleration", &amax_, 2.0).positive().unit("m/s^2").describe("acceleration bound");
  }

 private:
  mppi::VectorSpec state_, control_;
  double amax_ = 2.0;
  mppi::DynamicsCuda* cuda_ = nullptr;
};

}  // namespace mppi_spike

MPPI_EXPORT_PLUGIN(mppi_spike::SpikeDynamics, kDynamics, spike_double_integrator, "0.1.0",
                   "CUDA ABI spike: planar double integrator with a GPU rollout");
