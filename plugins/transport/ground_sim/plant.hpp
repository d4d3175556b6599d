// plant.hpp - the true ground robot of the `ground_sim` transport.
//
// One of the motion models of mppi/ground/models.hpp with its own
// parameters (so a run can have model error), always with reached velocities:
// each step of dt moves every reached velocity toward its command through the
// first-order actuator lag and the acceleration bounds (ground::reach), then
// applies wheel slip and integrates the pose (explicit Euler, pose in double).
//
// Slip (body frame, per step): the forward speed and the yaw rate keep a
// fraction (1 - s) of what the wheels give, s = slip_longitudinal + slip_noise
// z1 clamped to [0, 0.95]; the lateral speed gains slip_lateral * v * w (a
// skid that grows with the centripetal acceleration) + lateral_noise z2. The
// normals z are Philox4x32-10 (mppi/philox.hpp) with key = seed and counter
// {lo32(step), hi32(step), 0x534C4950 ("SLIP"), 0}. Without slip the step is
// exactly ground::step_lane with the reached velocities.
#pragma once

#include <array>
#include <cstdint>

#include "mppi/ground/models.hpp"

namespace mppi {
namespace gsim {

struct SlipParams {
  double longitudinal = 0.0;   ///< mean fraction of the wheels' speed lost [0, 0.95]
  double lateral = 0.0;        ///< side slip per centripetal acceleration [s]
  double noise = 0.0;          ///< standard deviation of the longitudinal fraction per step
  double lateral_noise = 0.0;  ///< standard deviation of the lateral slip speed per step [m/s]
  bool any() const { return longitudinal != 0.0 || lateral != 0.0 || noise != 0.0 || lateral_noise != 0.0; }
};

struct PlantState {
  double x = 0.0, y = 0.0, theta = 0.0;                 ///< pose [m, m, rad]
  std::array<float, ground::kMaxChannels> v{0, 0, 0};   ///< reached velocities (the wheels')
  double vx = 0.0, vy = 0.0, wz = 0.0;                  ///< body twist after slip [m/s, m/s, rad/s]
};

class Plant {
 public:
  /// tau: actuator time constant [s] (0: none).
  void configure(const ground::ModelParams& params, double tau, const SlipParams& slip, std::uint64_t seed);
  void reset(double x, double y, double theta);
  /// One step of dt under the command u (params().channels values, clamped to the bounds).
  void step(double dt, const float* u);
  const PlantState& state() const { return s_; }
  const ground::ModelParams& params() const { return P_; }
  std::uint64_t steps() const { return steps_; }

 private:
  ground::ModelParams P_;
  double tau_ = 0.0;
  SlipParams slip_;
  std::uint64_t seed_ = 0;
  double cached_dt_ = -1.0;
  ground::StepConstants C_;
  PlantState s_;
  std::uint64_t steps_ = 0;
};

/// Pose rates of the model of P at heading th under velocities w (P.channels
/// values): ground::pose_rates for P.model.
void pose_rates(const ground::ModelParams& P, float th, const float* w, float* dx, float* dy, float* dth);

/// Two standard normals for step `index` of stream `tag` (Philox4x32-10, key = seed).
void normals2(std::uint64_t seed, std::uint64_t index, std::uint32_t tag, double* z0, double* z1);

}  // namespace gsim
}  // namespace mppi
