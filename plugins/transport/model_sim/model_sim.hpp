// `model_sim` transport: a minimal lock-step simulator that integrates the
// pipeline's own dynamics plugin. Commands are applied `delay` seconds after
// the state they were computed from (default: the measured computation time),
// so the controller's latency is felt by the simulated vehicle.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "mppi/dynamics.hpp"
#include "mppi/transport.hpp"
#include "mppi/world/progress.hpp"

namespace mppi::plugins {

class ModelSim final : public Transport {
 public:
  ClockMode clock_mode() const override { return ClockMode::kSimulated; }
  void start() override;
  double now() const override { return t_; }
  StateSample latest_state() override;
  void send_command(const CommandOut& cmd) override;
  /// One trajectory.csv row per control step: the true state now and the
  /// command just computed (stdio buffer set once: no allocation here).
  void report(const IterationReport& r) override;
  void stop() override;
  ~ModelSim() override;
  void advance_to(double t) override;
  bool finished(std::string* reason) const override;
  std::vector<Metric> metrics() const override;
  const float* true_state() const override { return x_.data(); }

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  static constexpr int kQueue = 256;
  struct Pending {
    double time = 0.0;
    std::array<float, 16> u{};
  };

  void pop_into_current();
  void apply_due();
  void open_trajectory(const std::string& dir);
  void integrate(double h);

  // parameters
  std::vector<double> initial_state_;
  double delay_ = -1.0;
  double step_param_ = 0.0;
  bool write_trajectory_ = true;
  // state
  const Dynamics* dyn_ = nullptr;
  int nx_ = 0, nu_ = 0;
  double step_ = 0.01;
  double t_ = 0.0;
  bool fresh_ = false;
  bool finite_ = true;
  bool goal_reached_ = false;
  std::vector<float> x_, x_next_, u_;
  std::array<Pending, kQueue> queue_{};
  int head_ = 0, count_ = 0;
  std::uint64_t commands_ = 0;
  double distance_ = 0.0;
  std::array<double, 3> last_pos_{};
  std::unique_ptr<MissionProgress> progress_;
  std::array<float, 16> last_cmd_{};
  std::FILE* traj_ = nullptr;
  std::vector<char> traj_buffer_;
};

}  // namespace mppi::plugins
