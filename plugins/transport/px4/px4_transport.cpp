// px4_transport.cpp - the `px4` transport: the controller on a PX4 vehicle in
// Offboard mode over PX4's uXRCE-DDS topics (px4_msgs), no ROS 2 and no
// bridge (docs/px4.md).
//
// In: fmu/out/vehicle_odometry (NED/FRD, checked and converted to ENU/FLU
// once, mppi/px4/frames.hpp, then to the state by the dynamics),
// fmu/out/vehicle_status_v1 and fmu/out/vehicle_command_ack; best effort
// readers (PX4's writers are best effort). Out: fmu/in/offboard_control_mode
// (the heartbeat), the configured setpoint (vehicle_thrust_setpoint +
// vehicle_torque_setpoint, vehicle_rates_setpoint or actuator_motors) and,
// only when configured, fmu/in/vehicle_command (Offboard, arm; land as the
// fallback). What goes out when is mppi::px4::Offboard's decision
// (mppi/px4/offboard.hpp): no setpoint before valid odometry and a healthy
// status, fallbacks on stale odometry or a failsafe command, never an arm
// command unless configured, every PX4 mode change logged.
//
// Threads as in the dds transport: Fast DDS's listeners validate and convert
// (state through a lock-free slot), one I/O thread of ours runs the Offboard
// logic and publishes; the control loop only copies into a slot.
//
// Clocks: wall by default (the time of a sample is its arrival time: PX4's
// stamps are on its boot clock or the agent's, see docs/px4.md). lockstep:
// simulated time with mppi_sim --px4 (the lock-step protocol of mppi_dds:
// /clock, mppi/step, sim/status); the samples' timestamps are then the
// simulated time in microseconds, and the heartbeat rate is kept in it.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <thread>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "mppi/dds/latest_slot.hpp"
#include "mppi/dds/lockstep.hpp"
#include "mppi/dds/participant.hpp"
#include "mppi/dynamics.hpp"
#include "mppi/interruptible_sleep.hpp"
#include "mppi/px4/frames.hpp"
#include "mppi/px4/offboard.hpp"
#include "mppi/px4/setpoints.hpp"
#include "mppi/px4/vehicle.hpp"
#include "mppi/px4/wire.hpp"
#include "mppi/transport.hpp"
#include "rosgraph_msgs/msg/ClockPubSubTypes.h"

namespace mppi {
namespace px4 {
namespace {

namespace fdds = eprosima::fastdds::dds;
namespace msg = px4_msgs::msg::dds_;

double wall_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

struct StateBuf {
  double time = 0.0;
  std::vector<float> x;
};
struct CommandBuf {
  double time = 0.0;
  bool failsafe = false;
  std::vector<float> u;
};
struct RatesBuf {
  bool valid = false;
  Vec3 rates{0, 0, 0};  // body FLU, on the nominal trajectory one step after the next command
};

template <class Msg, class Fn>
void take_all(fdds::DataReader* reader, Fn&& fn) {
  Msg m;
  fdds::SampleInfo info;
  while (reader->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
    if (info.valid_data) fn(m);
}

}  // namespace

class Px4Transport : public Transport {
 public:
  ~Px4Transport() override { shutdown(); }

  ClockMode clock_mode() const override { return lockstep_ ? ClockMode::kSimulated : ClockMode::kWall; }
  double now() const override { return lockstep_ ? sync_->now() : wall_seconds(); }

  void start() override {
    if (lockstep_) {
      if (!sync_->await_simulator([this] { return state_count_.load() > 0; }, nullptr))
        log_warn("lock-step: no clock from the simulator within " + std::to_string(lockstep_timeout_) +
                 " s (is mppi_sim --px4 running on domain " + std::to_string(domain_id_) + "?)");
      return;
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_for_state_);
    while (std::chrono::steady_clock::now() < deadline && !stop_requested() && state_count_.load() == 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }

  StateSample latest_state() override {
    if (state_slot_.update()) {
      have_state_ = true;
      fresh_pending_ = true;
    }
    StateSample s;
    if (!have_state_) return s;
    const StateBuf& b = state_slot_.front();
    s.time = b.time;
    s.x = b.x.data();
    s.fresh = fresh_pending_;
    fresh_pending_ = false;
    return s;
  }

  void send_command(const CommandOut& cmd) override {
    CommandBuf& b = command_slot_.back();
    b.time = lockstep_ ? std::max(cmd.time, sync_->now()) : cmd.time;
    b.failsafe = cmd.failsafe;
    std::copy(cmd.u, cmd.u + nu_, b.u.begin());
    command_slot_.publish();
    ring();
  }

  void report(const IterationReport& r) override {
    if (setpoint_ != SetpointKind::kBodyRates) return;
    RatesBuf& b = rates_slot_.back();
    // The setpoint of the next command is published before this report arrives: the rates
    // predicted one step after that command's time (two steps after this iteration's state).
    b.valid = r.nominal_states && r.nx == nx_ && r.horizon >= 1;
    const int row = std::min(2, r.horizon);
    if (b.valid)
      for (int i = 0; i < 3; ++i) b.rates[i] = r.nominal_states[row * nx_ + rate_index_[i]];
    rates_slot_.publish();
  }

  void advance_to(double t) override {
    if (lockstep_) sync_->advance_to(t);
  }
  bool finished(std::string* reason) const override { return lockstep_ && sync_->finished(reason); }
  void stop() override { shutdown(); }

  std::vector<Metric> metrics() const override {
    std::lock_guard<std::mutex> lk(logic_mutex_);
    auto d = [](std::uint64_t v) { return static_cast<double>(v); };
    std::vector<Metric> m = {
        {"px4_odom_received", d(odom_received_.load())},
        {"px4_odom_accepted", d(state_count_.load())},
        {"px4_odom_dropped_nan", d(dropped_nan_.load())},
        {"px4_odom_dropped_quaternion", d(dropped_quaternion_.load())},
        {"px4_odom_dropped_frame", d(dropped_frame_.load())},
        {"px4_odom_dropped_stale", d(dropped_stale_.load())},
        {"px4_odom_dropped_out_of_order", d(dropped_order_.load())},
        {"px4_odom_dropped_conversion", d(dropped_convert_.load())},
        {"px4_status_received", d(status_received_.load())},
        {"px4_acks_received", d(acks_received_.load())},
        {"px4_publish_errors", d(publish_errors_.load())},
    };
    if (logic_) {
      m.push_back({"px4_heartbeats", d(logic_->heartbeats())});
      m.push_back({"px4_setpoints", d(logic_->setpoints())});
      m.push_back({"px4_fallback_setpoints", d(logic_->fallback_setpoints())});
      m.push_back({"px4_fallbacks", d(logic_->fallbacks())});
      m.push_back({"px4_stale_odometry", d(logic_->stale_odometry())});
      m.push_back({"px4_optimizer_failures", d(logic_->optimizer_failures())});
      m.push_back({"px4_vehicle_commands", d(logic_->commands_sent())});
      m.push_back({"px4_vehicle_commands_refused", d(logic_->commands_refused())});
      m.push_back({"px4_mode_changes", d(logic_->mode_changes())});
      m.push_back({"px4_disarmed_in_flight", d(logic_->disarmed_in_flight())});
    }
    return m;
  }

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override {
    p.add("domain_id", &domain_id_, 0).range(0, 232).describe("DDS domain id (PX4's UXRCE_DDS_DOM_ID, the agent's)");
    p.add("px4_namespace", &px4_ns_, std::string(""))
        .describe("PX4's uXRCE-DDS client namespace (uxrce_dds_client start -n NS, PX4_UXRCE_DDS_NS): topics rt/NS/fmu/...");
    p.add("node_name", &node_name_, std::string("mppi_px4")).describe("node name announced on ros_discovery_info");
    p.add("setpoint", &setpoint_word_, std::string("thrust_torque"))
        .choices({"thrust_torque", "body_rates", "actuator_motors"})
        .describe("what goes to PX4: vehicle_thrust_setpoint + vehicle_torque_setpoint (normalised, FRD), "
                  "vehicle_rates_setpoint (the nominal trajectory's body rates one step after the command, normalised thrust) "
                  "or actuator_motors (rotor thrust fractions)");
    p.add("fallback", &fallback_word_, std::string("hover")).choices({"hover", "land", "stop_heartbeat"})
        .describe("on stale odometry or optimizer failure while in control: hover setpoint, VEHICLE_CMD_NAV_LAND, "
                  "or stop the heartbeat (PX4's own failsafe after COM_OF_LOSS_T)");
    p.add("heartbeat_rate", &hb_rate_, 10.0).range(2.5, 1000).unit("Hz")
        .describe("OffboardControlMode rate; PX4 leaves Offboard when it falls to about 2 Hz");
    p.add("odom_timeout", &odom_timeout_, 0.2).positive().unit("s").describe("no accepted odometry for this long: stale (fallback)");
    p.add("status_timeout", &status_timeout_, 1.5).positive().unit("s").describe("no vehicle_status for this long: no setpoints (PX4 sends it at up to 5 Hz and on changes)");
    p.add("max_sample_age", &max_sample_age_, 0.5).positive().unit("s")
        .describe("odometry whose timestamp_sample is older than its timestamp by more than this is stale (dropped)");
    p.add("arm", &arm_, false).describe("send the arm command (never unless set; never again after a disarm)");
    p.add("set_offboard", &set_offboard_, false).describe("send the switch to Offboard (VEHICLE_CMD_DO_SET_MODE 1, 6)");
    p.add("offboard_delay", &offboard_delay_, 1.0).at_least(0).unit("s").describe("heartbeat time before the first vehicle command");
    p.add("command_retry", &command_retry_, 1.0).positive().unit("s").describe("repeat an unanswered vehicle command after this long");
    p.add("max_thrust", &max_thrust_, 0.0).at_least(0).unit("N")
        .describe("the vehicle's documented maximum collective thrust (normalisation); 0: the dynamics' (all rotors at full speed)");
    p.add("max_torque", &max_torque_, std::vector<double>{}).unit("N m")
        .describe("the vehicle's maximum torques about body x, y, z (normalisation); empty: the dynamics'");
    p.add("normalisation_tolerance", &norm_tol_, 0.05).range(0.0, 1.0)
        .describe("max_thrust / max_torque may differ from the dynamics' by this fraction");
    p.add("odometry_frame", &pose_frame_word_, std::string("ned")).choices({"ned", "frd"})
        .describe("VehicleOdometry.pose_frame expected (only NED is supported: world FRD has no heading reference)");
    p.add("velocity_frame", &velocity_frame_word_, std::string("any")).choices({"any", "ned", "body_frd", "frd"})
        .describe("VehicleOdometry.velocity_frame expected: ned, body_frd or any of the two (world frd is not supported)");
    p.add("odometry_topic", &odom_topic_, std::string("fmu/out/vehicle_odometry")).describe("PX4 topic (under the namespace)");
    p.add("status_topic", &status_topic_, std::string("fmu/out/vehicle_status_v1"))
        .describe("PX4 topic; the _v1 suffix is VehicleStatus' MESSAGE_VERSION on PX4 v1.16 (vehicle_status on v1.15)");
    p.add("command_ack_topic", &ack_topic_, std::string("fmu/out/vehicle_command_ack")).describe("PX4 topic");
    p.add("lockstep", &lockstep_, false).describe("step with mppi_sim --px4 in simulated time (no PX4 involved)");
    p.add("lockstep_timeout", &lockstep_timeout_, 30.0).positive().unit("s").describe("give up when the simulator's clock stops for this long (wall)");
    p.add("lockstep_state_grace", &lockstep_state_grace_, 0.5).at_least(0).unit("s").describe("wait this long (wall) for a new step's odometry");
    p.add("lockstep_resend", &lockstep_resend_, 0.5).positive().unit("s").describe("repeat the step's acknowledgement after this long (wall)");
    p.add("wait_for_state", &wait_for_state_, 5.0).at_least(0).unit("s").describe("start(): wait this long (wall) for the first odometry");
    p.add("loopback_only", &loopback_only_, true).describe("UDPv4 on 127.0.0.1 only (the agent on this host), no multicast");
    p.add("shared_memory", &shared_memory_, false).describe("Fast DDS shared-memory transport (same host only)");
    p.add("interfaces", &interfaces_, std::vector<std::string>{}).describe("UDPv4 interface whitelist when loopback_only is false");
    p.add("peers", &peers_, std::vector<std::string>{}).describe("initial peers (addresses) for unicast discovery");
    p.add("multicast", &multicast_, true).describe("multicast discovery when loopback_only is false");
    p.add("profile_file", &profile_file_, std::string("")).describe("Fast DDS XML profiles file");
  }

  bool on_validate(std::string* error) const override {
    if (pose_frame_word_ != "ned") {
      *error = "odometry_frame '" + pose_frame_word_ + "' is not supported: the controller needs a world frame with a "
               "heading reference (NED); give PX4's EKF2 a heading (magnetometer, GNSS yaw or vision) and use ned";
      return false;
    }
    if (velocity_frame_word_ == "frd") {
      *error = "velocity_frame 'frd' (world FRD, arbitrary heading) is not supported: use ned, body_frd or any";
      return false;
    }
    if (!max_torque_.empty() && max_torque_.size() != 3) {
      *error = "max_torque needs 3 values (about body x, y, z) or none, got " + std::to_string(max_torque_.size());
      return false;
    }
    for (double v : max_torque_)
      if (!(v > 0)) { *error = "max_torque values must be > 0 N m"; return false; }
    return true;
  }

  void on_init(const InitContext& ctx) override {
    dyn_ = ctx.dynamics;
    if (!dyn_) throw PluginError("the px4 transport needs the pipeline's dynamics (for the conversions)");
    logger_ = ctx.logger;
    nx_ = dyn_->nx();
    nu_ = dyn_->nu();
    parse_setpoint_kind(setpoint_word_, &setpoint_);
    parse_fallback(fallback_word_, &fallback_);
    if (velocity_frame_word_ == "ned") want_velocity_frame_ = kVelocityFrameNed;
    else if (velocity_frame_word_ == "body_frd") want_velocity_frame_ = kVelocityFrameBodyFrd;
    check_vehicle();
    for (int i = 0; i < 3; ++i) {
      state_slot_.buffer(i).x.assign(nx_, 0.f);
      command_slot_.buffer(i).u.assign(nu_, 0.f);
    }
    scratch_x_.assign(nx_, 0.f);

    OffboardConfig oc;
    oc.setpoint = setpoint_;
    oc.fallback = fallback_;
    oc.heartbeat_rate = hb_rate_;
    oc.odom_timeout = odom_timeout_;
    oc.status_timeout = status_timeout_;
    oc.arm = arm_;
    oc.set_offboard = set_offboard_;
    oc.offboard_delay = offboard_delay_;
    oc.command_retry = command_retry_;
    logic_ = std::make_unique<Offboard>(oc, [this](const std::string& m) { log_info(m); },
                                        [this](const std::string& m) { log_warn(m); });
    if (arm_) log_warn("arm: true: this controller sends the arm command to PX4 once its checks pass");

    if (!profile_file_.empty() && std::filesystem::path(profile_file_).is_relative() && !ctx.config_dir.empty())
      profile_file_ = (std::filesystem::path(ctx.config_dir) / profile_file_).string();
    dds::NodeOptions o;
    o.shared_participant = true;
    o.domain_id = domain_id_;
    o.node_name = node_name_;
    o.loopback_only = loopback_only_;
    o.shared_memory = shared_memory_;
    o.interfaces = interfaces_;
    o.peers = peers_;
    o.multicast = multicast_;
    o.profile_file = profile_file_;
    std::string err;
    node_ = dds::Node::create(o, &err);
    if (!node_) throw PluginError(err);
    dds::ControllerLockstep::Timing timing;
    timing.timeout = lockstep_timeout_;
    timing.state_grace = lockstep_state_grace_;
    timing.resend = lockstep_resend_;
    sync_ = std::make_unique<dds::ControllerLockstep>(timing, nullptr, [this] { ring(); });
    auto need = [&](auto* e) {
      if (!e) throw PluginError(err);
      return e;
    };
    odom_listener_.self = this;
    status_listener_.self = this;
    ack_listener_.self = this;
    need(node_->make_reader_raw(topic(px4_ns_, odom_topic_), new dds::SafePubSubType<msg::VehicleOdometry_PubSubType>(),
                                reader_qos(), &odom_listener_, &err));
    need(node_->make_reader_raw(topic(px4_ns_, status_topic_), new dds::SafePubSubType<msg::VehicleStatus_PubSubType>(),
                                reader_qos(), &status_listener_, &err));
    need(node_->make_reader_raw(topic(px4_ns_, ack_topic_), new dds::SafePubSubType<msg::VehicleCommandAck_PubSubType>(),
                                reader_qos(), &ack_listener_, &err));
    if (lockstep_) {
      dds::ControllerLockstep::Topics topics;
      if (!sync_->attach(*node_, topics, true, &err)) throw PluginError(err);
      dds::QosSpec rq;
      step_writer_ = need(node_->make_writer<rosgraph_msgs::msg::dds_::Clock_PubSubType>(topics.step.name, rq, &err));
    }
    hb_writer_ = need(node_->make_writer_raw(topic(px4_ns_, "fmu/in/offboard_control_mode"),
                                             new dds::SafePubSubType<msg::OffboardControlMode_PubSubType>(), writer_qos(), &err));
    switch (setpoint_) {
      case SetpointKind::kThrustTorque:
        thrust_writer_ = need(node_->make_writer_raw(topic(px4_ns_, "fmu/in/vehicle_thrust_setpoint"),
                                                     new dds::SafePubSubType<msg::VehicleThrustSetpoint_PubSubType>(), writer_qos(), &err));
        torque_writer_ = need(node_->make_writer_raw(topic(px4_ns_, "fmu/in/vehicle_torque_setpoint"),
                                                     new dds::SafePubSubType<msg::VehicleTorqueSetpoint_PubSubType>(), writer_qos(), &err));
        break;
      case SetpointKind::kBodyRates:
        rates_writer_ = need(node_->make_writer_raw(topic(px4_ns_, "fmu/in/vehicle_rates_setpoint"),
                                                    new dds::SafePubSubType<msg::VehicleRatesSetpoint_PubSubType>(), writer_qos(), &err));
        break;
      case SetpointKind::kActuatorMotors:
        motors_writer_ = need(node_->make_writer_raw(topic(px4_ns_, "fmu/in/actuator_motors"),
                                                     new dds::SafePubSubType<msg::ActuatorMotors_PubSubType>(), writer_qos(), &err));
        break;
    }
    if (arm_ || set_offboard_ || fallback_ == Fallback::kLand) {
      dds::QosSpec cq;  // commands: reliable (PX4's reader is best effort: it still matches)
      cq.depth = 10;
      command_writer_ = need(node_->make_writer_raw(topic(px4_ns_, "fmu/in/vehicle_command"),
                                                    new dds::SafePubSubType<msg::VehicleCommand_PubSubType>(), cq, &err));
    }
    if (!node_->announce(&err)) throw PluginError(err);
    log_info("PX4 offboard on domain " + std::to_string(domain_id_) + ", " + topic(px4_ns_, "fmu/...") + ": setpoint " +
             setpoint_word_ + " (max thrust " + std::to_string(limits_.max_thrust) + " N), fallback " + fallback_word_ +
             ", heartbeat " + std::to_string(hb_rate_) + " Hz" + (arm_ ? ", arms" : "") +
             (set_offboard_ ? ", switches to Offboard" : ""));
    running_.store(true);
    io_thread_ = std::thread([this] { io_loop(); });
  }

 private:
  // Configuration checks that need the vehicle: one line each (PluginError).
  void check_vehicle() {
    std::string why;
    if (!probe_limits(*dyn_, &limits_, &why))
      throw PluginError("setpoint '" + setpoint_word_ + "' needs the vehicle's thrust and rotor limits: " + why);
    auto off = [&](double given, double vehicle) { return std::fabs(given - vehicle) > norm_tol_ * vehicle; };
    if (max_thrust_ > 0) {
      if (off(max_thrust_, limits_.max_thrust))
        throw PluginError("max_thrust " + std::to_string(max_thrust_) + " N does not match the vehicle: its rotors give " +
                          std::to_string(limits_.max_thrust) + " N at full speed (normalisation_tolerance " +
                          std::to_string(norm_tol_) + "); fix max_thrust or the dynamics' parameters");
      limits_.max_thrust = max_thrust_;
    }
    if (!(limits_.max_thrust > limits_.hover_thrust))
      throw PluginError("max_thrust " + std::to_string(limits_.max_thrust) + " N cannot lift the vehicle (hover " +
                        std::to_string(limits_.hover_thrust) + " N)");
    if (max_torque_.size() == 3) {
      for (int i = 0; i < 3; ++i) {
        if (off(max_torque_[i], limits_.max_torque[i]))
          throw PluginError("max_torque[" + std::to_string(i) + "] " + std::to_string(max_torque_[i]) +
                            " N m does not match the vehicle: its rotors give " + std::to_string(limits_.max_torque[i]) +
                            " N m (normalisation_tolerance " + std::to_string(norm_tol_) + ")");
        limits_.max_torque[i] = max_torque_[i];
      }
    }
    // A multicopter in Offboard takes thrust along body z only.
    std::vector<float> u(nu_, 0.f);
    dyn_->nominal_control(u.data());
    WrenchData w;
    dyn_->command_to_wrench(u.data(), &w, &why);
    if (setpoint_ != SetpointKind::kActuatorMotors &&
        (std::fabs(w.force[0]) > 1e-6 * limits_.max_thrust || std::fabs(w.force[1]) > 1e-6 * limits_.max_thrust))
      throw PluginError("setpoint '" + setpoint_word_ + "': the dynamics' thrust has a lateral part, which PX4's "
                        "multicopter Offboard does not take; use actuator_motors");
    if (setpoint_ == SetpointKind::kBodyRates) {
      const VectorSpec& s = dyn_->state_spec();
      const char* names[3] = {"p", "q", "r"};
      for (int i = 0; i < 3; ++i) {
        rate_index_[i] = -1;
        for (int k = 0; k < s.size(); ++k)
          if (s.elements[k].name == names[i]) rate_index_[i] = k;
        if (rate_index_[i] < 0)
          throw PluginError("setpoint 'body_rates' needs body rates p, q, r in the dynamics' state; this state has "
                            "none: use thrust_torque or actuator_motors");
      }
    }
    hover_u_ = u;
  }

  void log_warn(const std::string& m) const { if (logger_) logger_->warn(instance_name() + ": " + m); }
  void log_info(const std::string& m) const { if (logger_) logger_->info(instance_name() + ": " + m); }
  void ring() {
    bell_.store(true, std::memory_order_release);
    io_cv_.notify_one();
  }
  void count_drop(std::atomic<std::uint64_t>* c, const std::string& why) {
    if (c->fetch_add(1) < 3) log_warn("odometry dropped: " + why);
  }

  // ---- listeners ----
  struct OdomListener : fdds::DataReaderListener {
    Px4Transport* self = nullptr;
    void on_data_available(fdds::DataReader* r) override {
      take_all<msg::VehicleOdometry_>(r, [&](const auto& m) { self->on_odometry(m); });
    }
  };
  struct StatusListener : fdds::DataReaderListener {
    Px4Transport* self = nullptr;
    void on_data_available(fdds::DataReader* r) override {
      take_all<msg::VehicleStatus_>(r, [&](const auto& m) { self->on_status(m); });
    }
  };
  struct AckListener : fdds::DataReaderListener {
    Px4Transport* self = nullptr;
    void on_data_available(fdds::DataReader* r) override {
      take_all<msg::VehicleCommandAck_>(r, [&](const auto& m) { self->on_ack(m); });
    }
  };

  void on_odometry(const msg::VehicleOdometry_& m) {
    std::lock_guard<std::mutex> lk(listener_mutex_);
    odom_received_.fetch_add(1);
    Odometry o;
    from_wire(m, &o);
    std::string why;
    const OdometryError e = odometry_to_ros(o, &odom_scratch_, &why);
    switch (e) {
      case OdometryError::kNone: break;
      case OdometryError::kNonFinite: count_drop(&dropped_nan_, why); return;
      case OdometryError::kZeroQuaternion:
      case OdometryError::kNotUnitQuaternion: count_drop(&dropped_quaternion_, why); return;
      case OdometryError::kPoseFrame:
      case OdometryError::kVelocityFrame: count_drop(&dropped_frame_, why); return;
    }
    if (want_velocity_frame_ != 0 && o.velocity_frame != want_velocity_frame_) {
      count_drop(&dropped_frame_, "velocity_frame " + std::to_string(o.velocity_frame) + ", configured " +
                                      velocity_frame_word_);
      return;
    }
    // 0 is "no stamp" for PX4 (simulated time starts at 0 in lock-step).
    if ((o.timestamp == 0 && !lockstep_) || (o.timestamp_sample != 0 && (o.timestamp_sample > o.timestamp ||
                                                         to_seconds(o.timestamp - o.timestamp_sample) > max_sample_age_))) {
      count_drop(&dropped_stale_, "timestamp " + std::to_string(o.timestamp) + " us, timestamp_sample " +
                                      std::to_string(o.timestamp_sample) + " us: no stamp, or the sample is older than "
                                      "max_sample_age " + std::to_string(max_sample_age_) + " s or after its timestamp");
      return;
    }
    if (have_stamp_ && o.timestamp <= last_timestamp_) {
      if (o.timestamp < last_timestamp_) count_drop(&dropped_order_, "timestamp " + std::to_string(o.timestamp) +
                                                                         " us is not after the last accepted one");
      return;  // equal: a repeated sample (lock-step repeats a step until answered)
    }
    if (!dyn_->state_from_odometry(odom_scratch_, scratch_x_.data(), &why)) {
      count_drop(&dropped_convert_, why);
      return;
    }
    have_stamp_ = true;
    last_timestamp_ = o.timestamp;
    const double stamp = to_seconds(o.timestamp_sample ? o.timestamp_sample : o.timestamp);
    StateBuf& b = state_slot_.back();
    b.time = lockstep_ ? stamp : wall_seconds();
    std::copy(scratch_x_.begin(), scratch_x_.end(), b.x.begin());
    state_slot_.publish();
    state_count_.fetch_add(1);
    {
      std::lock_guard<std::mutex> lg(logic_mutex_);
      logic_->on_odometry(lockstep_ ? to_seconds(o.timestamp) : wall_seconds());
    }
    if (lockstep_) sync_->on_state(to_seconds(o.timestamp));
    ring();
  }

  void on_status(const msg::VehicleStatus_& m) {
    status_received_.fetch_add(1);
    Status s;
    from_wire(m, &s);
    std::lock_guard<std::mutex> lg(logic_mutex_);
    logic_->on_status(lockstep_ ? to_seconds(m.timestamp()) : wall_seconds(), s);
  }

  void on_ack(const msg::VehicleCommandAck_& m) {
    acks_received_.fetch_add(1);
    std::lock_guard<std::mutex> lg(logic_mutex_);
    logic_->on_ack(m.command(), m.result());
  }

  // ---- the I/O thread ----
  void io_loop() {
    bool have_command = false;
    while (running_.load()) {
      {
        std::unique_lock<std::mutex> lk(io_mutex_);
        io_cv_.wait_for(lk, std::chrono::milliseconds(5), [this] { return bell_.load() || !running_.load(); });
        bell_.store(false);
      }
      if (rates_slot_.update()) rates_ = rates_slot_.front();
      bool fresh = command_slot_.update();
      have_command = have_command || fresh;
      if (!lockstep_) {
        act(wall_seconds(), fresh);
        continue;
      }
      sync_->command_due(fresh);  // notes re-send requests
      // The step is the newer of the clock and the state the command was computed from (the
      // state of a step may arrive before its clock).
      auto step_time = [&] { return have_command ? std::max(sync_->now(), command_slot_.front().time) : sync_->now(); };
      if (fresh) act(step_time(), true);
      double ack_t;
      if (sync_->acknowledgement_due(&ack_t)) {
        // A command sent just before the step ended goes out before the acknowledgement.
        if (command_slot_.update()) {
          have_command = true;
          act(step_time(), true);
        } else if (!fresh) {
          act(step_time(), false);  // a step without a command: heartbeat and vehicle commands
        }
        rosgraph_msgs::msg::dds_::Clock_ ck;
        const Stamp st = Stamp::from_seconds(std::max(ack_t, step_time()));
        ck.clock().sec(st.sec);
        ck.clock().nanosec(st.nanosec);
        step_writer_->write(&ck);
      }
    }
  }

  // One decision of the Offboard logic at t and its publication.
  void act(double t, bool fresh) {
    const CommandBuf& c = command_slot_.front();
    Decision d;
    {
      std::lock_guard<std::mutex> lg(logic_mutex_);
      d = logic_->step(t, fresh, c.failsafe);
    }
    const std::uint64_t ts = lockstep_ ? to_us(t) : to_us(wall_seconds());
    if (d.heartbeat) {
      msg::OffboardControlMode_ hb;
      to_wire(flags_for(setpoint_), ts, &hb);
      if (!hb_writer_->write(&hb)) publish_errors_.fetch_add(1);
    }
    if (d.setpoint) publish_setpoint(d.fallback ? hover_u_.data() : c.u.data(), d.fallback, ts);
    for (int k = 0; k < d.command_count; ++k) {
      if (!command_writer_) continue;
      msg::VehicleCommand_ vc;
      to_wire(d.commands[k], ts, &vc);
      if (!command_writer_->write(&vc)) publish_errors_.fetch_add(1);
      log_info("vehicle command " + std::to_string(d.commands[k].command) + " (" +
               std::to_string(d.commands[k].param1) + ", " + std::to_string(d.commands[k].param2) + ") sent");
    }
  }

  void publish_setpoint(const float* u, bool hover, std::uint64_t ts) {
    std::string why;
    bool ok = true;
    switch (setpoint_) {
      case SetpointKind::kThrustTorque: {
        WrenchData w;
        if (!(ok = dyn_->command_to_wrench(u, &w, &why))) break;
        std::array<float, 3> th, tq;
        normalise_wrench(w, limits_, &th, &tq);
        msg::VehicleThrustSetpoint_ a;
        a.timestamp(ts);
        a.timestamp_sample(ts);
        a.xyz(th);
        msg::VehicleTorqueSetpoint_ b;
        b.timestamp(ts);
        b.timestamp_sample(ts);
        b.xyz(tq);
        // Torque first: with both stamped alike PX4 applies the pair when the thrust arrives.
        ok = torque_writer_->write(&b) && thrust_writer_->write(&a);
        break;
      }
      case SetpointKind::kBodyRates: {
        WrenchData w;
        if (!(ok = dyn_->command_to_wrench(u, &w, &why))) break;
        std::array<float, 3> th, tq;
        normalise_wrench(w, limits_, &th, &tq);
        const Vec3 r = hover || !rates_.valid ? Vec3{0, 0, 0} : flu_to_frd(rates_.rates);
        msg::VehicleRatesSetpoint_ a;
        a.timestamp(ts);
        a.roll(static_cast<float>(r[0]));
        a.pitch(static_cast<float>(r[1]));
        a.yaw(static_cast<float>(r[2]));
        a.thrust_body(th);
        a.reset_integral(false);
        ok = rates_writer_->write(&a);
        break;
      }
      case SetpointKind::kActuatorMotors: {
        ActuatorsData ad;
        if (!(ok = dyn_->command_to_actuators(u, &ad, &why))) break;
        std::array<float, 12> ctl;
        motors_from_rotor_speeds(ad.velocity, limits_, &ctl);
        msg::ActuatorMotors_ a;
        a.timestamp(ts);
        a.timestamp_sample(ts);
        a.reversible_flags(0);
        a.control(ctl);
        ok = motors_writer_->write(&a);
        break;
      }
    }
    if (!ok && publish_errors_.fetch_add(1) < 3) log_warn("setpoint not published: " + (why.empty() ? "write failed" : why));
  }

  void shutdown() {
    if (running_.exchange(false)) {
      io_cv_.notify_all();
      if (io_thread_.joinable()) io_thread_.join();
    }
    if (io_thread_.joinable()) io_thread_.join();
    if (sync_) sync_->detach();
    node_.reset();
  }

  // parameters
  int domain_id_ = 0;
  std::string px4_ns_, node_name_, setpoint_word_, fallback_word_, pose_frame_word_, velocity_frame_word_;
  std::string odom_topic_, status_topic_, ack_topic_, profile_file_;
  double hb_rate_ = 10, odom_timeout_ = 0.2, status_timeout_ = 1.5, max_sample_age_ = 0.5, offboard_delay_ = 1,
         command_retry_ = 1, max_thrust_ = 0, norm_tol_ = 0.05;
  std::vector<double> max_torque_;
  bool arm_ = false, set_offboard_ = false, lockstep_ = false;
  double lockstep_timeout_ = 30, lockstep_state_grace_ = 0.5, lockstep_resend_ = 0.5, wait_for_state_ = 5;
  bool loopback_only_ = true, shared_memory_ = false, multicast_ = true;
  std::vector<std::string> interfaces_, peers_;

  // context
  const Dynamics* dyn_ = nullptr;
  Logger* logger_ = nullptr;
  int nx_ = 0, nu_ = 0;
  SetpointKind setpoint_ = SetpointKind::kThrustTorque;
  Fallback fallback_ = Fallback::kHover;
  std::uint8_t want_velocity_frame_ = 0;  // 0: NED or BODY_FRD
  VehicleLimits limits_;
  std::vector<float> hover_u_;
  int rate_index_[3] = {-1, -1, -1};

  // DDS
  std::unique_ptr<dds::Node> node_;
  std::unique_ptr<dds::ControllerLockstep> sync_;
  OdomListener odom_listener_;
  StatusListener status_listener_;
  AckListener ack_listener_;
  fdds::DataWriter *hb_writer_ = nullptr, *thrust_writer_ = nullptr, *torque_writer_ = nullptr,
                   *rates_writer_ = nullptr, *motors_writer_ = nullptr, *command_writer_ = nullptr,
                   *step_writer_ = nullptr;

  // logic (listeners and the I/O thread)
  mutable std::mutex logic_mutex_;
  std::unique_ptr<Offboard> logic_;

  // handoffs
  dds::LatestSlot<StateBuf> state_slot_;
  dds::LatestSlot<CommandBuf> command_slot_;
  dds::LatestSlot<RatesBuf> rates_slot_;
  RatesBuf rates_;
  bool have_state_ = false, fresh_pending_ = false;

  // listener side
  std::mutex listener_mutex_;
  OdometryData odom_scratch_;
  std::vector<float> scratch_x_;
  bool have_stamp_ = false;
  std::uint64_t last_timestamp_ = 0;

  // I/O thread
  std::thread io_thread_;
  std::atomic<bool> running_{false}, bell_{false};
  std::mutex io_mutex_;
  std::condition_variable io_cv_;

  std::atomic<std::uint64_t> odom_received_{0}, state_count_{0}, dropped_nan_{0}, dropped_quaternion_{0},
      dropped_frame_{0}, dropped_stale_{0}, dropped_order_{0}, dropped_convert_{0}, status_received_{0},
      acks_received_{0}, publish_errors_{0};
};

}  // namespace px4
}  // namespace mppi

MPPI_EXPORT_PLUGIN(mppi::px4::Px4Transport, kTransport, px4, "1.0.0",
                   "PX4 Offboard over uXRCE-DDS (px4_msgs): odometry and status in, heartbeat and setpoints out");
