// mppi/px4/sim_link.hpp - the PX4 side of mppi_sim --px4: the simulated
// vehicle speaks PX4's uXRCE-DDS topics and conventions, in lock-step with the
// px4 transport (the protocol of mppi/dds/lockstep.hpp: the controller
// answers each step on mppi/step after its PX4 messages).
//
// Each step at simulated time t: vehicle_odometry (NED/FRD, stamped t in us,
// best effort + transient local like PX4's writers) and, at status_rate or
// when it changed, vehicle_status_v1; then ground_truth/odom and /clock
// (SimulatorLockstep). After the controller's answer: its heartbeats and
// vehicle commands go through VehicleSim (Offboard only with the heartbeat,
// left after COM_OF_LOSS_T, acks on vehicle_command_ack), and the setpoint of
// the stream the heartbeat selects is applied if PX4 would take it: thrust +
// torque (de-normalised with the vehicle's limits, to the model's control by
// invert_command), body rates + thrust (a proportional rate controller gives
// the torque) or actuator motors (thrust fractions -> rotor speeds).
// Simplification: this is not PX4's flight stack. Outside Offboard, and
// before arming, the vehicle holds the dynamics' nominal control (hover
// thrust, no torque): it does not fly PX4's position or land modes.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <condition_variable>
#include <string>
#include <thread>
#include <vector>

#include "mppi/dds/lockstep.hpp"
#include "mppi/dds/participant.hpp"
#include "mppi/dds/simulator_loop.hpp"
#include "mppi/px4/setpoints.hpp"
#include "mppi/px4/vehicle.hpp"

namespace px4_msgs { namespace msg { namespace dds_ { class VehicleOdometry_; class VehicleStatus_; } } }

namespace mppi {
namespace px4 {

namespace fdds = eprosima::fastdds::dds;

struct SimLinkOptions {
  std::string px4_namespace;     ///< PX4's client namespace ("" = rt/fmu/...)
  VehicleConfig vehicle;
  double status_rate = 5.0;      ///< [Hz] vehicle_status (PX4's cap)
  std::uint8_t velocity_frame = kVelocityFrameNed;
  double rate_gain = 0.15;       ///< body rates mode: normalised torque per rad/s of rate error
  double setpoint_wait = 0.25;   ///< [wall s] wait for the step's setpoint after the controller's answer
  double step_period = 0.02;     ///< [s] simulated time between steps: a stream whose newest setpoint is
                                 ///< older than 2.5 steps has stopped (no wait, the last one is used)
  double match_timeout = 30.0;   ///< [wall s] for the controller to appear
  double repeat = 0.25;          ///< [wall s] a step's odometry and status again while it waits for its answer
};

class SimLink {
 public:
  SimLink(const SimLinkOptions& options, const VehicleLimits& limits, Logger& log);
  ~SimLink();
  SimLink(const SimLink&) = delete;
  SimLink& operator=(const SimLink&) = delete;

  /// PX4's writers (odometry, status, acks) and readers (heartbeat,
  /// setpoints, vehicle_command) on `node`. False + one line.
  bool attach(dds::Node& node, std::string* error);
  void detach();
  /// Waits until the controller's heartbeat writer and odometry reader matched.
  bool await_controller(const std::atomic<bool>& stop);
  /// vehicle_odometry for t (estimate may be null: none) and vehicle_status when due.
  void publish(double t, const OdometryData* estimate);
  /// After the controller answered step t: heartbeats, commands (acks), the
  /// vehicle's mode; then the wire target for the dynamics: *wrench true and
  /// force xyz + torque xyz (FLU, N, N m), or rotor speeds. `rates_flu`: the
  /// vehicle's body rates (body-rates mode). False: no setpoint applies (hold).
  bool command_for(double t, const Vec3& rates_flu, bool* wrench, std::vector<double>* target);
  const VehicleSim& vehicle() const { return vehicle_; }
  std::vector<Metric> metrics() const;

  // ---- inputs (listeners, tests) ----
  void on_heartbeat(std::uint64_t ts, const ControlModeFlags& f);
  void on_command(std::uint64_t ts, std::uint32_t command, float p1, float p2);
  void on_thrust(std::uint64_t ts, const std::array<float, 3>& xyz);
  void on_torque(std::uint64_t ts, const std::array<float, 3>& xyz);
  void on_rates(std::uint64_t ts, const Vec3& frd, const std::array<float, 3>& thrust);
  void on_motors(std::uint64_t ts, const std::array<float, 12>& control);

 private:
  struct Listeners;
  void publish_status(double t);
  void start_repeater();
  void stop_repeater();

  SimLinkOptions opt_;
  VehicleLimits lim_;
  Logger& log_;
  VehicleSim vehicle_;
  dds::Node* node_ = nullptr;
  std::unique_ptr<Listeners> listeners_;
  fdds::DataWriter *odom_writer_ = nullptr, *status_writer_ = nullptr, *ack_writer_ = nullptr;
  fdds::DataReader *hb_reader_ = nullptr, *thrust_reader_ = nullptr, *torque_reader_ = nullptr,
                   *rates_reader_ = nullptr, *motors_reader_ = nullptr, *command_reader_ = nullptr;
  // the step's messages, repeated while it waits (repeater thread)
  mutable std::mutex repeat_mu_;
  std::condition_variable repeat_cv_;
  std::thread repeater_;
  bool repeater_stop_ = false, waiting_ = false, have_odom_wire_ = false;
  std::chrono::steady_clock::time_point waiting_since_{};
  std::unique_ptr<px4_msgs::msg::dds_::VehicleOdometry_> odom_wire_;
  std::unique_ptr<px4_msgs::msg::dds_::VehicleStatus_> status_wire_;
  std::uint64_t repeats_ = 0;
  double last_status_ = -1e300;
  bool status_dirty_ = true;

  // inbox (listeners -> simulation thread)
  struct Heartbeat { std::uint64_t ts; ControlModeFlags f; };
  struct Command { std::uint64_t ts; std::uint32_t command; float p1, p2; };
  mutable std::mutex mu_;
  std::vector<Heartbeat> heartbeats_;
  std::vector<Command> commands_;
  std::uint64_t thrust_ts_ = 0, torque_ts_ = 0, rates_ts_ = 0, motors_ts_ = 0;
  std::array<float, 3> thrust_{0, 0, 0}, torque_{0, 0, 0}, rates_thrust_{0, 0, 0};
  Vec3 rates_{0, 0, 0};
  std::array<float, 12> motors_{};
  std::uint64_t setpoints_received_ = 0;

  // counters (simulation thread)
  std::uint64_t applied_ = 0, refused_ = 0, late_ = 0, commands_handled_ = 0, offboard_steps_ = 0, refused_seen_ = 0;
};

/// run_simulator_loop (mppi/dds/simulator_loop.hpp) with the vehicle on PX4's
/// topics: each step the estimate goes out through `px4` (NED odometry), the
/// truth and the clock through `link`; the answer is the controller's
/// acknowledgement; the command is `px4`'s target (or the nominal control
/// while no setpoint applies). Adds px4_sim_* metrics to the result's.
dds::SimulatorLoopResult run_px4_simulator_loop(Transport& sim, const Dynamics& dyn, ReferenceProvider* reference,
                                                dds::SimulatorLockstep& link, SimLink& px4,
                                                const dds::SimulatorLoopOptions& options, Logger& log,
                                                const std::atomic<bool>& stop, std::vector<Metric>* px4_metrics);

}  // namespace px4
}  // namespace mppi
