// mppi/dds/lockstep.hpp - the lock-step protocol between a controller and a
// simulator on DDS, both halves.
//
// One step at simulated time t (docs/dds.md, "Clocks and lock-step"):
//   1. the simulator publishes `odom` (stamped t), `ground_truth/odom` and
//      `/clock` = t (SimulatorLockstep::publish_step);
//   2. the controller computes from the state and sends its command stamped t,
//      or, when it sends none, acknowledges the step on `mppi/step` = t
//      (ControllerLockstep::advance_to, then the I/O thread);
//   3. the simulator waits for a command stamped >= t or an acknowledgement
//      >= t (SimulatorLockstep::await_answer), applies it and advances to
//      t + 1/rate;
//   4. the controller's advance_to(t + 1/rate) waits until the clock reaches
//      that time and the odometry for it arrived.
// Lost samples while the peers match: the simulator repeats the step's
// odometry and clock every `repeat` seconds until answered; the controller
// re-sends its last command (or acknowledgement) every `resend` seconds while
// it waits. At the end the simulator publishes `sim/status` (finished=true,
// the reason in `message`). Every wait is bounded (`timeout`, wall seconds).
// Nothing depends on the wall-clock rate. Waits read time and sleep through
// a WaitClock (a fake one in tests).
//
// Topics (relative names get the node's namespace), all ROS 2 default QoS
// unless configured: /clock and mppi/step rosgraph_msgs/Clock, sim/status
// diagnostic_msgs/DiagnosticArray, odom and ground_truth/odom nav_msgs/Odometry,
// command/motor_speed actuator_msgs/Actuators, command/wrench
// geometry_msgs/WrenchStamped or cmd_vel geometry_msgs/TwistStamped.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "mppi/dds/participant.hpp"
#include "mppi/dds/wait_clock.hpp"
#include "mppi/types.hpp"

namespace nav_msgs { namespace msg { namespace dds_ { class Odometry_; } } }
namespace rosgraph_msgs { namespace msg { namespace dds_ { class Clock_; } } }

namespace mppi {
namespace dds {

/// A stamp within this of a step's time names that step [s].
constexpr double kStepEpsilon = 1e-6;

/// A topic of the protocol: ROS 2 name ("" = not used) and QoS.
struct TopicSpec {
  std::string name;
  QosSpec qos;
};

/// The controller's half: follows the simulator's clock (also for a
/// controller with use_sim_time that does not step), waits in advance_to(),
/// acknowledges steps without a command, asks for re-sends, and learns the
/// simulator's end of run.
///
/// Threads: on_clock/on_state/on_finished from the DDS listeners (or a test);
/// now(), command_sent(), advance_to(), await_simulator() from the control
/// thread; command_due() and send_acknowledgement() from the one I/O thread
/// that publishes. now(), command_sent() and the I/O calls are lock-free and
/// do not allocate; advance_to() waits (on the WaitClock) by design.
class ControllerLockstep {
 public:
  struct Timing {
    double timeout = 30.0;     ///< wall seconds without the simulator's next clock: the run fails
    double state_grace = 0.5;  ///< wall seconds to wait for a new step's odometry
    double resend = 0.5;       ///< wall seconds between re-sends while waiting
  };
  struct Topics {
    TopicSpec clock{"/clock", {}};
    TopicSpec step{"mppi/step", {}};     ///< "": steps without a command are not acknowledged
    TopicSpec status{"sim/status", {}};  ///< "": the simulator's end of run is not followed
  };

  /// `clock`: the WaitClock of every wait (null: a SteadyWaitClock of its
  /// own). `wake_io`: rung when the I/O thread has something to send (an
  /// acknowledgement, a re-send); may be empty.
  explicit ControllerLockstep(const Timing& timing, WaitClock* clock = nullptr,
                              std::function<void()> wake_io = {});
  ~ControllerLockstep();
  ControllerLockstep(const ControllerLockstep&) = delete;
  ControllerLockstep& operator=(const ControllerLockstep&) = delete;

  /// Makes the clock reader (topics.clock) and, with `lockstep`, the
  /// sim/status reader and the mppi/step writer on `node`, which must outlive
  /// them (see detach()). False + one line in *error.
  bool attach(Node& node, const Topics& topics, bool lockstep, std::string* error);
  /// Deletes what attach() made (before the node goes); also done on destruction.
  void detach();

  // ---- inputs (any thread) ----
  /// A clock sample [s]: the clock never goes back.
  void on_clock(double t);
  /// The stamp of an accepted odometry sample [s].
  void on_state(double stamp);
  /// The simulator ended the run.
  void on_finished(const std::string& reason);

  // ---- the control thread ----
  /// The newest clock received [s] (0 before the first).
  double now() const { return clock_.load(std::memory_order_acquire); }
  std::uint64_t clock_count() const { return clock_count_.load(); }
  /// Clock samples refused: nanosec >= 1e9.
  std::uint64_t bad_clock_count() const { return bad_clock_.load(); }
  /// Clock / simulator-status samples that could not be decoded, process-wide
  /// (SafePubSubType::refused()).
  static std::uint64_t undecodable_clock();
  static std::uint64_t undecodable_status();
  /// Start of a lock-step run: waits (timing.timeout at most) until
  /// have_state() and a clock came, then until `command_writer` (may be null)
  /// has matched the simulator's reader, so that the first command is not
  /// lost. False when no clock came: the run is then failed (finished()).
  bool await_simulator(const std::function<bool()>& have_state, fdds::DataWriter* command_writer);
  /// A command for the current step went out (lock-free).
  void command_sent() { command_since_advance_ = true; }
  /// Ends the step: acknowledges it when no command went out since the last
  /// call, then waits until the clock reaches t (re-sends every
  /// timing.resend; gives up after timing.timeout: the run is failed) and the
  /// odometry stamped with that clock arrived (timing.state_grace at most; a
  /// missing state is the failsafe's business). Returns at once once the
  /// simulator finished.
  void advance_to(double t);
  /// The simulator finished (its reason) or the lock-step failed (timeout).
  bool finished(std::string* reason) const;
  bool failed() const { return failed_.load(); }

  // ---- the I/O thread ----
  /// Called on every wake-up with whether a new command is to be published:
  /// true when a command (the new one, or the last one again on a re-send)
  /// must go out now.
  bool command_due(bool fresh_command);
  /// After command_due(): true and the step's time in *t when an
  /// acknowledgement is due now (the caller publishes it, or calls
  /// send_acknowledgement()).
  bool acknowledgement_due(double* t);
  /// acknowledgement_due() and, if due, the write on mppi/step.
  void send_acknowledgement();

  const Timing& timing() const { return timing_; }
  const Topics& topics() const { return topics_; }

 private:
  struct Listeners;
  void ring() { if (wake_io_) wake_io_(); }

  Timing timing_;
  Topics topics_;
  std::unique_ptr<WaitClock> own_clock_;
  WaitClock* wc_;
  std::function<void()> wake_io_;
  Node* node_ = nullptr;
  std::unique_ptr<Listeners> listeners_;
  fdds::DataReader* clock_reader_ = nullptr;
  fdds::DataReader* status_reader_ = nullptr;
  fdds::DataWriter* step_writer_ = nullptr;
  bool acks_enabled_ = true;

  std::atomic<double> clock_{0.0};
  std::atomic<double> last_stamp_{-1e300};
  std::atomic<std::uint64_t> clock_count_{0}, bad_clock_{0};
  std::atomic<bool> finished_{false}, failed_{false};
  mutable std::mutex reason_mutex_;
  std::string reason_;

  bool command_since_advance_ = false;  // control thread
  std::atomic<bool> ack_pending_{false}, resend_{false};
  std::atomic<double> ack_time_{0.0};
  bool have_command_ = false, last_was_ack_ = false;  // I/O thread
};

/// The simulator's half: publishes each step (odometry, ground truth, clock),
/// waits for the controller's answer and publishes the end of run. The
/// command arrives as the wire's numbers (rotor speeds, or force xyz and
/// torque xyz); turning them into the model's control vector is the caller's.
///
/// Threads: on_command/on_acknowledgement from the DDS listeners (or a test);
/// everything else from the one thread that runs the simulation.
class SimulatorLockstep {
 public:
  struct Options {
    bool wrench = false;    ///< commands on command/wrench (WrenchStamped), else command/motor_speed (Actuators)
    /// Commands on `cmd_vel` as geometry_msgs/TwistStamped (a ground robot under Nav2's interface; the
    /// stamp names the step), numbers linear x, y, z, angular x, y, z (mppi/dds/twist.hpp). Overrides wrench.
    bool twist = false;
    std::string twist_topic = "cmd_vel";
    double timeout = 30.0;  ///< wall seconds: matching the controller, and each step's answer
    double repeat = 0.25;   ///< wall seconds between repeats of a step's odometry and clock
    std::string frame_id = "world";            ///< odometry header.frame_id
    std::string truth_frame_id;                ///< ground_truth/odom header.frame_id ("": frame_id)
    std::string child_frame_id = "base_link";  ///< odometry child_frame_id
    std::string status_name = "mppi_sim";      ///< name and hardware_id of the sim/status entry
  };
  enum class Answer {
    kCommand,       ///< a command stamped for the step (its numbers given back)
    kAcknowledged,  ///< the controller's mppi/step for the step: it sent no command
    kStopped,       ///< *stop was raised while waiting
    kTimeout,       ///< nothing within Options::timeout
  };

  explicit SimulatorLockstep(const Options& options, WaitClock* clock = nullptr);
  ~SimulatorLockstep();
  SimulatorLockstep(const SimulatorLockstep&) = delete;
  SimulatorLockstep& operator=(const SimulatorLockstep&) = delete;

  /// Writers of odom, ground_truth/odom, /clock and sim/status and readers of
  /// the command and mppi/step on `node` (which must outlive them, see
  /// detach()); announce the node afterwards. False + one line in *error.
  bool attach(Node& node, std::string* error);
  void detach();
  /// The node attach() was given (null before).
  const Node* node() const { return node_; }
  const Options& options() const { return options_; }

  /// Waits (Options::timeout at most) until the controller's command writer
  /// and its readers of odom and /clock are matched (volatile samples
  /// written before would be lost). False when they did not match in time or
  /// *stop was raised.
  bool await_controller(const std::atomic<bool>* stop);
  /// Publishes the step at t [s]: `estimate` on odom and `truth` on
  /// ground_truth/odom (each may be null: not published), stamped t in the
  /// configured frames, then /clock = t.
  void publish_step(double t, const OdometryData* estimate, const OdometryData* truth);
  /// Lock-step: waits for the answer to the step published last (time t):
  /// a command stamped >= t or an acknowledgement >= t. Every Options::repeat
  /// seconds without one the step's odometry and clock go out again.
  Answer await_answer(double t, const std::atomic<bool>* stop, std::vector<double>* command);
  /// Free run: the newest command's numbers (if any came) and how many came so far.
  std::uint64_t latest_command(std::vector<double>* command) const;
  /// End of run: sim/status with finished=true and `reason`; waits up to 2 s
  /// for the controller's acknowledgement of it.
  void finish(const std::string& reason);
  /// Step repeats so far (await_answer).
  std::uint64_t repeats() const { return repeats_; }

  // ---- inputs (any thread) ----
  void on_command(double stamp, const std::vector<double>& values);
  void on_acknowledgement(double t);

 private:
  struct Listeners;
  void write_step();

  Options options_;
  std::unique_ptr<WaitClock> own_clock_;
  WaitClock* wc_;
  Node* node_ = nullptr;
  std::unique_ptr<Listeners> listeners_;
  fdds::DataWriter* odom_writer_ = nullptr;
  fdds::DataWriter* truth_writer_ = nullptr;
  fdds::DataWriter* clock_writer_ = nullptr;
  fdds::DataWriter* status_writer_ = nullptr;
  fdds::DataReader* command_reader_ = nullptr;
  fdds::DataReader* ack_reader_ = nullptr;

  // the step published last (repeated while waiting)
  std::unique_ptr<nav_msgs::msg::dds_::Odometry_> estimate_wire_, truth_wire_;
  std::unique_ptr<rosgraph_msgs::msg::dds_::Clock_> clock_wire_;
  bool have_estimate_ = false;
  OdometryData scratch_;
  std::uint64_t repeats_ = 0;

  // the inbox (listeners -> simulation thread)
  mutable std::mutex mu_;
  std::vector<double> values_;
  double stamp_ = -1e300, ack_ = -1e300;
  std::uint64_t received_ = 0;
};

}  // namespace dds
}  // namespace mppi
