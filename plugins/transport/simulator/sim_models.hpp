// Building blocks of the `simulator` transport: random numbers, the true
// quadrotor plant (rigid body + rotor lag + rotor drag), the wind, the sensors
// and the state estimator. All in double, no allocation after construction.
//
// The plant is deliberately separate from the controller's prediction model:
// it integrates at the physics rate (500 Hz by default) with RK4, its rotors
// follow the commanded speeds through a first-order lag, it feels rotor drag
// and wind, and its mass and inertia differ from the nominal values by the
// per-trial model-error factors. Only the shared formulas of
// mppi/quadrotor/model.hpp (rotation, allocation, derivative, power)
// are reused.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "mppi/quadrotor/model.hpp"

namespace mppi {
namespace sim {

// ---------------------------------------------------------------------------
/// Small deterministic generator (xoshiro256** seeded by splitmix64) with
/// Box-Muller normals: the same numbers on every platform for a given seed.
class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) { reseed(seed); }
  void reseed(std::uint64_t seed);
  std::uint64_t next();
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Standard normal.
  double normal();

 private:
  std::uint64_t s_[4] = {0, 0, 0, 0};
  bool has_spare_ = false;
  double spare_ = 0.0;
};

/// A seed for an independent stream derived from the trial seed and a tag.
std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t tag);

// ---------------------------------------------------------------------------
/// Wind force (world frame, N), as BOARR models it: a mean force with a
/// variance redrawn every physics step, plus a gust of its own mean and
/// variance during the last `gust_duration` seconds of every `gust_period`.
struct WindParams {
  bool enabled = true;
  std::array<double, 3> mean{1.0, 0.0, 0.0};       ///< [N]
  double variance = 0.5;                           ///< [N^2] per component along the mean's direction
  std::array<double, 3> gust_mean{0.0, 1.0, 0.0};  ///< [N]
  double gust_variance = 0.5;                      ///< [N^2]
  double gust_period = 20.0;                       ///< [s]
  double gust_duration = 5.0;                      ///< [s], at the end of each period
};

class Wind {
 public:
  void configure(const WindParams& p, std::uint64_t seed) { p_ = p; rng_.reseed(seed); }
  /// True while the gust blows at time t.
  bool gust_active(double t) const;
  /// Draws the force for the physics step starting at t.
  void sample(double t, double* f);

 private:
  WindParams p_;
  Rng rng_;
};

// ---------------------------------------------------------------------------
/// The true vehicle. State in the model's layout (quad::StateIndex) in
/// double, rotor speeds w[4] [rad/s].
struct PlantParams {
  quad::Params<double> body;      ///< true mass, inertia, allocation constants, rotor limits
  double tau_up = 0.0125;         ///< motor time constant while speeding up [s]
  double tau_down = 0.025;        ///< motor time constant while slowing down [s]
  double rotor_drag = 8.06428e-5; ///< per rotor: F = -|w| c v_perp [N s/m per rad/s]
  double ground_height = 0.0;     ///< z of the ground plane [m]
  double rest_height = 0.05;      ///< centre height above the ground when resting on it [m]
};

class Plant {
 public:
  void configure(const PlantParams& p) { p_ = p; }
  const PlantParams& params() const { return p_; }
  /// Hover at position p with yaw psi, rotor speeds at the hover speed.
  void reset_hover(const double* p, double yaw);
  /// One physics step of dt with the commanded rotor speeds and an external
  /// world-frame force (wind).
  void step(double dt, const double* w_cmd, const double* ext_force);

  const double* x() const { return x_.data(); }
  double* mutable_x() { return x_.data(); }
  const double* w() const { return w_.data(); }
  double* mutable_w() { return w_.data(); }
  /// Specific force (non-gravitational acceleration) in the body frame at the
  /// end of the last step: what an ideal accelerometer reads [m/s^2].
  const double* specific_force_body() const { return f_body_.data(); }
  /// Rotor speed after one lag step from w towards w_cmd (exact solution of
  /// the first-order lag with the asymmetric time constants), clamped.
  double lag(double w, double w_cmd, double dt) const;
  bool on_ground() const { return on_ground_; }
  /// Vertical speed at the last touchdown (negative: downwards) [m/s].
  double touchdown_speed() const { return touchdown_vz_; }

 private:
  PlantParams p_;
  std::array<double, quad::kStateDim> x_{};
  std::array<double, 4> w_{};
  std::array<double, 3> f_body_{};
  bool on_ground_ = false;
  double touchdown_vz_ = 0.0;
};

// ---------------------------------------------------------------------------
/// Sensor noise (BOARR's sensors: ADIS16448 IMU, GPS 0.05 m / 0.05 m/s)
/// and the estimator. The estimator ("filter") is
///  * attitude: a complementary filter on the rotation matrix, propagated with
///    the bias-corrected gyro at the IMU (physics) rate and pulled towards the
///    attitude measurement (an attitude sensor / magnetometer+tilt fusion,
///    noise attitude_noise per axis) with gain k_att per measurement; the gyro
///    bias is estimated by the integral term k_bias;
///  * position and velocity: per world axis a 2-state Kalman filter [p, v],
///    predicted with the accelerometer rotated by the estimated attitude
///    (minus gravity), corrected by GPS position and velocity;
///  * body rates: gyro minus the estimated bias.
struct SensorParams {
  bool noise = true;
  double gps_rate = 10.0;          ///< [Hz]
  double gps_position_noise = 0.05;  ///< sigma [m]
  double gps_velocity_noise = 0.05;  ///< sigma [m/s]
  double attitude_rate = 50.0;     ///< [Hz]
  double attitude_noise = 0.01;    ///< sigma per axis [rad]
  double gyro_noise_density = 3.394e-4;  ///< [rad/s/sqrt(Hz)]
  double gyro_bias_walk = 3.8785e-5;     ///< [rad/s^2/sqrt(Hz)]
  double accel_noise_density = 0.004;    ///< [m/s^2/sqrt(Hz)]
  double accel_bias_walk = 0.006;        ///< [m/s^3/sqrt(Hz)]
};

struct EstimatorParams {
  double k_att = 0.05;             ///< attitude correction gain per measurement (0..1)
  double k_bias = 0.002;           ///< gyro-bias gain per measurement [1/s]
  double accel_process_noise = 0.2;  ///< KF acceleration noise density [m/s^2/sqrt(Hz)]
  double gravity = 9.81;
};

/// Pose and twist as the estimator sees them (world ENU, body FLU rates).
struct Estimate {
  std::array<double, 3> position{};
  std::array<double, 9> R{1, 0, 0, 0, 1, 0, 0, 0, 1};  ///< body to world, row-major
  std::array<double, 3> velocity{};   ///< world frame
  std::array<double, 3> rates{};      ///< body frame
};

class Estimator {
 public:
  void configure(const SensorParams& s, const EstimatorParams& e, std::uint64_t seed);
  /// Initialise from the true state (the vehicle starts where it is told).
  void reset(const double* x_true);
  /// One IMU period: reads the plant (truth) through noisy sensors at time t
  /// (after the physics step of length dt) and updates the estimate.
  void step(double t, double dt, const Plant& plant);
  const Estimate& estimate() const { return est_; }
  const std::array<double, 3>& gyro_bias() const { return gyro_bias_; }

 private:
  void kf_predict(double dt, const double* a_world);
  void kf_update(int axis, int which, double z, double var);
  SensorParams s_;
  EstimatorParams e_;
  Rng rng_;
  Estimate est_;
  // sensor state
  std::array<double, 3> gyro_bias_{};   ///< true (drifting) bias
  std::array<double, 3> accel_bias_{};
  std::array<double, 3> bias_est_{};    ///< estimated gyro bias
  double next_gps_ = 0.0, next_att_ = 0.0;
  // per-axis KF covariance [Ppp, Ppv, Pvv]
  std::array<std::array<double, 3>, 3> P_{};
};

// ---- small rotation helpers (row-major 3x3) ----
void rot_from_euler_zxy(double phi, double theta, double psi, double* R);
/// R <- R * exp([w]x dt) (Rodrigues), then re-orthonormalised.
void rot_integrate(double* R, const double* w, double dt);
/// Small-angle rotation vector of R_a^T R_b (axis * angle) in the a frame.
void rot_error(const double* Ra, const double* Rb, double* e);
/// A rotation exp([e]x) for a rotation vector e.
void rot_exp(const double* e, double* R);
void mat_mul(const double* A, const double* B, double* C);

}  // namespace sim
}  // namespace mppi
