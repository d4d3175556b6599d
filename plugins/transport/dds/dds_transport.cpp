// dds_transport.cpp - the `dds` transport: the controller on a ROS 2 network.
//
// Threads: Fast DDS's reception threads run the listeners (validate, convert
// with the dynamics plugin, hand the state over through a lock-free slot);
// one I/O thread of ours does every publication (command, path, rollouts,
// diagnostics, lock-step acknowledgements). The control loop only copies into
// preallocated slots (send_command, report) and reads the latest state: no
// lock, no allocation, no DDS call on its side.
//
// Clocks: ClockMode::kWall by default (now() = system time, the state's time
// is its arrival time, so clock offsets between hosts cannot fake freshness).
// use_sim_time: now() follows the received clock topic, the state's time is
// its header stamp. lockstep: ClockMode::kSimulated; the executive calls
// advance_to(t), which waits until the simulator's clock reached t and the
// odometry for t arrived. The clock, the lock-step waits, the step
// acknowledgements and the simulator's end of run are the controller's half
// of the protocol in mppi_dds (mppi/dds/lockstep.hpp, docs/dds.md).
//
// Goals: only wire-level checks here (finite position, frame id); the
// executive decides whether a goal is inside the controller's map.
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

#include "actuator_msgs/msg/ActuatorsPubSubTypes.h"
#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "geometry_msgs/msg/PoseStampedPubSubTypes.h"
#include "geometry_msgs/msg/WrenchStampedPubSubTypes.h"
#include "mppi/dds/latest_slot.hpp"
#include "mppi/dds/lockstep.hpp"
#include "mppi/dds/participant.hpp"
#include "mppi/dds/wire.hpp"
#include "mppi/dynamics.hpp"
#include "mppi/interruptible_sleep.hpp"
#include "mppi/log_text.hpp"
#include "mppi/transport.hpp"
#include "mppi/voxel_grid.hpp"
#include "ros2_node.hpp"
#include "nav2_io.hpp"
#include "nav_msgs/msg/OdometryPubSubTypes.h"
#include "nav_msgs/msg/PathPubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"
#include "visualization_msgs/msg/MarkerArrayPubSubTypes.h"

namespace mppi {
namespace dds {
namespace {

double wall_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

struct StateBuf {
  double time = 0.0;   // on the transport's clock
  double stamp = 0.0;  // header stamp
  std::vector<float> x;
};
struct CommandBuf {
  double time = 0.0;
  double computation_time = 0.0;
  bool failsafe = false;
  std::vector<float> u;
};
struct ReportBuf {
  std::uint64_t iteration = 0;
  double time = 0.0, iteration_ms = 0.0, ess = 0.0, min_cost = 0.0, mean_cost = 0.0;
  int failsafe = 0, horizon = 0, nx = 0, rollout_count = 0;
  std::vector<float> nominal;   // (T+1) x nx
  std::vector<float> rollouts;  // rollout_count x (T+1) x nx
};
struct GoalBuf {
  Pose pose;
};
struct CloudBuf {
  std::vector<std::array<float, 3>> points;
};

/// The per-topic QoS parameters: <key>_reliability and <key>_depth.
struct TopicParams {
  std::string name;
  std::string reliability = "reliable";
  int depth = 10;
  QosSpec qos() const {
    QosSpec q;
    parse_reliability(reliability, &q.reliable);
    q.depth = depth;
    return q;
  }
};

}  // namespace

class DdsTransport : public Transport {
 public:
  DdsTransport() = default;
  ~DdsTransport() override { shutdown(); }

  ClockMode clock_mode() const override { return lockstep_ ? ClockMode::kSimulated : ClockMode::kWall; }

  double now() const override {
    if (lockstep_ || use_sim_time_) return sync_->now();
    return wall_seconds();
  }

  void start() override {
    ros2_.start();
    // Wait (bounded) for the first state (and clock) so the run does not begin in failsafe.
    if (lockstep_) {
      if (!sync_->await_simulator([this] { return state_count_.load() > 0; }, command_writer_))
        log_warn("lock-step: no clock from the simulator on '" + clock_.name + "' within " +
                 std::to_string(lockstep_timeout_) + " s (is mppi_sim running on domain " +
                 std::to_string(domain_id_) + "?)");
      return;
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_for_state_);
    while (std::chrono::steady_clock::now() < deadline && !stop_requested()) {
      const bool have_state = state_count_.load() > 0;
      const bool have_clock = !use_sim_time_ || sync_->clock_count() > 0;
      if (have_state && have_clock) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }

  StateSample latest_state() override {
    if (state_slot_.update()) {
      have_state_ = true;
      fresh_pending_ = true;
    }
    apply_map_update();
    StateSample s;
    if (!have_state_) return s;
    const StateBuf& b = state_slot_.front();
    s.time = b.time;
    s.x = b.x.data();
    s.fresh = fresh_pending_;
    fresh_pending_ = false;
    return s;
  }

  bool poll_goal(Pose* goal) override {
    if (!goal_slot_.update()) return false;
    *goal = goal_slot_.front().pose;
    return true;
  }

  // A follow_path goal's path (ros2_node.hpp) first, then a path from Nav2's path topic (nav2_io.hpp).
  bool poll_path(std::vector<Pose>* path) override { return ros2_.poll_path(path) || nav2_.poll_path(path); }

  // Nav2's speed_limit in m/s (nav2_io.hpp): the executive lowers the Reference's speed limit to it.
  double speed_limit() const override { return nav2_.speed_limit_mps(); }

  void send_command(const CommandOut& cmd) override {
    const float* u = ros2_.command(cmd.u);  // lifecycle: null while not commanding
    if (!u) return;
    CommandBuf& b = command_slot_.back();
    // Lock-step: the stamp names the step (the simulator waits for it), even
    // when the state it was computed from is older (a dropped state).
    b.time = lockstep_ ? std::max(cmd.time, sync_->now()) : cmd.time;
    b.computation_time = cmd.computation_time;
    b.failsafe = cmd.failsafe;
    std::copy(u, u + nu_, b.u.begin());
    command_slot_.publish();
    sync_->command_sent();
    ring();
  }

  void report(const IterationReport& r) override {
    ReportBuf& b = report_slot_.back();
    b.iteration = r.iteration;
    b.time = r.time;
    b.iteration_ms = r.iteration_ms;
    b.ess = r.effective_sample_size;
    b.min_cost = r.min_cost;
    b.mean_cost = r.mean_cost;
    b.failsafe = r.failsafe_state;
    const int steps = std::min(r.horizon + 1, max_steps_);
    b.horizon = r.nominal_states && r.nx == nx_ ? steps - 1 : -1;
    b.nx = nx_;
    if (b.horizon >= 0) std::copy(r.nominal_states, r.nominal_states + steps * nx_, b.nominal.begin());
    b.rollout_count = 0;
    if (r.rollout_states && r.rollout_count > 0 && r.nx == nx_ && r.horizon + 1 == steps) {
      const int n = std::min(r.rollout_count, max_rollouts_);
      std::copy(r.rollout_states, r.rollout_states + static_cast<std::size_t>(n) * steps * nx_, b.rollouts.begin());
      b.rollout_count = n;
    }
    report_slot_.publish();
    ring();
  }

  void advance_to(double t) override {
    if (lockstep_) sync_->advance_to(t);
  }

  bool finished(std::string* reason) const override {
    return (lockstep_ && sync_->finished(reason)) || ros2_.finished(reason);
  }

  void attach_controls(ExecutiveControls* controls) override { ros2_.attach_controls(controls); }

  void stop() override { shutdown(); }

  std::vector<Metric> metrics() const override {
    std::vector<Metric> m = {
        {"dds_odom_received", static_cast<double>(odom_received_.load())},
        {"dds_odom_accepted", static_cast<double>(state_count_.load())},
        {"dds_dropped_nan", static_cast<double>(dropped_nan_.load())},
        {"dds_dropped_frame", static_cast<double>(dropped_frame_.load())},
        {"dds_dropped_size", static_cast<double>(dropped_size_.load())},
        {"dds_dropped_out_of_order", static_cast<double>(dropped_order_.load())},
        {"dds_dropped_duplicate", static_cast<double>(dropped_duplicate_.load())},
        {"dds_dropped_conversion", static_cast<double>(dropped_convert_.load())},
        {"dds_dropped_stamp", static_cast<double>(dropped_stamp_.load())},
        {"dds_dropped_future", static_cast<double>(dropped_future_.load())},
        {"dds_dropped_position", static_cast<double>(dropped_position_.load())},
        {"dds_clock_resets", static_cast<double>(clock_resets_.load())},
        {"dds_undecodable_odom", static_cast<double>(undecodable(kOdomType))},
        {"dds_undecodable_goal", static_cast<double>(undecodable(kGoalType))},
        {"dds_undecodable_map", static_cast<double>(undecodable(kMapType))},
        {"dds_undecodable_clock", static_cast<double>(undecodable(kClockType))},
        {"dds_undecodable_sim_status", static_cast<double>(undecodable(kStatusType))},
        {"dds_bad_clock", static_cast<double>(sync_ ? sync_->bad_clock_count() : 0)},
        {"dds_goals_received", static_cast<double>(goals_received_.load())},
        {"dds_goals_refused", static_cast<double>(goals_refused_.load())},
        {"dds_maps_received", static_cast<double>(maps_received_.load())},
        {"dds_maps_dropped", static_cast<double>(maps_dropped_.load())},
        {"dds_commands_published", static_cast<double>(commands_published_.load())},
        {"dds_command_errors", static_cast<double>(command_errors_.load())},
        {"dds_clock_received", static_cast<double>(sync_ ? sync_->clock_count() : 0)},
    };
    ros2_.append_metrics(&m);
    m.push_back({"dds_dropped_tf", static_cast<double>(dropped_tf_.load())});
    for (const Metric& n : nav2_.metrics()) m.push_back(n);  // Nav2 interface (nav2_io.hpp)
    return m;
  }

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override {
    p.add("domain_id", &domain_id_, 0).range(0, 232).describe("DDS domain id (ROS_DOMAIN_ID)");
    p.add("namespace", &namespace_, std::string("")).describe("ROS 2 namespace of every relative topic, e.g. /uav1");
    p.add("node_name", &node_name_, std::string("mppi_controller")).describe("node name announced on ros_discovery_info");
    p.add("command_type", &command_type_, std::string("actuators")).choices({"actuators", "wrench", "twist", "twist_stamped"})
        .describe("actuator_msgs/Actuators (rotor speeds), geometry_msgs/WrenchStamped (thrust, torques), or a ground "
                  "robot's cmd_vel as geometry_msgs/Twist (Nav2 Jazzy) or TwistStamped (Nav2 Kilted)");
    nav2_.declare_parameters(p);
    declare_topic(p, "odom", &odom_, "odom", "state in (nav_msgs/Odometry)");
    declare_topic(p, "goal", &goal_, "goal_pose", "goals in (geometry_msgs/PoseStamped); empty: none");
    declare_topic(p, "command", &command_, "", "command out; empty: command/motor_speed or command/wrench");
    declare_topic(p, "optimal_path", &path_, "mppi/optimal_path", "optimal trajectory out (nav_msgs/Path); empty: off");
    declare_topic(p, "rollouts", &rollouts_, "mppi/rollouts", "rollout subsample out (visualization_msgs/MarkerArray); empty: off");
    declare_topic(p, "diagnostics", &diagnostics_, "/diagnostics", "status out (diagnostic_msgs/DiagnosticArray); empty: off");
    declare_topic(p, "clock", &clock_, "/clock", "simulated time in (rosgraph_msgs/Clock), used with use_sim_time or lockstep");
    declare_topic(p, "map", &map_, "", "occupied voxel centres in (sensor_msgs/PointCloud2); empty: off");
    declare_topic(p, "step", &step_, "mppi/step", "lock-step acknowledgement out (rosgraph_msgs/Clock) for steps without a command");
    declare_topic(p, "sim_status", &sim_status_, "sim/status", "end of run from mppi_sim (diagnostic_msgs/DiagnosticArray)");
    p.add("path_rate", &path_rate_, 10.0).at_least(0).unit("Hz").describe("optimal path publication rate, 0 = every iteration");
    p.add("rollouts_rate", &rollouts_rate_, 2.0).at_least(0).unit("Hz").describe("rollout markers rate (rate-limited), 0 = off");
    p.add("rollouts_max", &max_rollouts_, 20).range(0, 1000).describe("at most this many rollouts in a MarkerArray");
    p.add("diagnostics_rate", &diagnostics_rate_, 1.0).at_least(0).unit("Hz").describe("/diagnostics rate, 0 = off");
    p.add("profile_file", &profile_file_, std::string("")).describe("Fast DDS XML profiles file (its default participant profile is used; transport options below are then ignored)");
    p.add("use_sim_time", &use_sim_time_, false).describe("now() follows the clock topic; state time = header stamp");
    p.add("lockstep", &lockstep_, false).describe("step together with mppi_sim (ClockMode simulated): no test depends on wall-clock rate");
    p.add("lockstep_timeout", &lockstep_timeout_, 30.0).positive().unit("s").describe("give up when the simulator's clock stops for this long (wall time)");
    p.add("lockstep_state_grace", &lockstep_state_grace_, 0.5).at_least(0).unit("s").describe("wait this long (wall) for the state of a new step before going on without it");
    p.add("lockstep_resend", &lockstep_resend_, 0.5).positive().unit("s").describe("lock-step: send the last command again after this long (wall) without the next step");
    p.add("wait_for_state", &wait_for_state_, 5.0).at_least(0).unit("s").describe("start(): wait this long (wall) for the first state");
    p.add("max_future", &max_future_, 1.0).at_least(0).unit("s")
        .describe("odometry stamped more than this ahead of this receiver's clock is refused (0: no check)");
    p.add("clock_reset_after", &clock_reset_after_, 1.0).range(0, 3600).unit("s")
        .describe("odometry older than the last accepted sample, increasing, for this long (receiver time, at least "
                  "3 samples): the sender's clock restarted, its new time line is followed (counted)");
    p.add("max_position", &max_position_, 1.0e5).positive().unit("m")
        .describe("odometry with a position coordinate beyond +-this is refused");
    p.add("map_margin", &map_margin_, 100.0).unit("m")
        .describe("with a controller map: odometry farther than this outside the map's box is refused; < 0: no check");
    p.add("frame_id", &frame_id_, std::string("world")).describe("expected odometry header.frame_id (ENU world); empty: any");
    p.add("child_frame_id", &child_frame_id_, std::string("base_link")).describe("expected odometry child_frame_id (FLU body); empty: any");
    p.add("map_frame_id", &map_frame_id_, std::string("world")).describe("expected map cloud frame; empty: any");
    p.add("loopback_only", &loopback_only_, true).describe("UDPv4 on 127.0.0.1 only, unicast discovery, no multicast");
    p.add("shared_memory", &shared_memory_, false).describe("Fast DDS shared-memory transport (same host only)");
    p.add("interfaces", &interfaces_, std::vector<std::string>{}).describe("UDPv4 interface whitelist (addresses) when loopback_only is false; empty: all");
    p.add("peers", &peers_, std::vector<std::string>{}).describe("initial peers (addresses) for unicast discovery");
    p.add("multicast", &multicast_, true).describe("multicast discovery when loopback_only is false");
    p.add("security", &security_.enabled, false).describe("DDS-Security: authentication, access control, encryption");
    p.add("security_identity_ca", &security_.identity_ca, std::string("")).describe("identity CA certificate (PEM)");
    p.add("security_certificate", &security_.identity_certificate, std::string("")).describe("this participant's certificate (PEM)");
    p.add("security_private_key", &security_.private_key, std::string("")).describe("this participant's private key (PEM)");
    p.add("security_permissions_ca", &security_.permissions_ca, std::string("")).describe("permissions CA certificate (PEM)");
    p.add("security_governance", &security_.governance, std::string("")).describe("signed governance document (.p7s)");
    p.add("security_permissions", &security_.permissions, std::string("")).describe("signed permissions document (.p7s)");
    ros2_.declare(p);  // parameter services, lifecycle (ros2_node.hpp)
  }

  bool on_validate(std::string* error) const override {
    for (const TopicParams* t : std::initializer_list<const TopicParams*>{&odom_, &goal_, &command_, &path_, &rollouts_, &diagnostics_, &clock_, &map_,
                                 &step_, &sim_status_}) {
      bool r;
      if (!parse_reliability(t->reliability, &r)) {
        *error = "QoS reliability '" + t->reliability + "' for topic '" + t->name +
                 "' is not one of reliable, best_effort";
        return false;
      }
      if (t->depth < 1) { *error = "QoS depth for topic '" + t->name + "' must be >= 1"; return false; }
    }
    if (!nav2_.validate(error)) return false;
    if (odom_.name.empty()) { *error = "odom_topic must not be empty (the controller needs a state)"; return false; }
    if ((lockstep_ || use_sim_time_) && clock_.name.empty()) {
      *error = "clock_topic must be set with use_sim_time or lockstep";
      return false;
    }
    if (!profile_file_.empty() && (!interfaces_.empty() || !peers_.empty())) {
      *error = "profile_file and interfaces/peers both given: put the transport settings in the profile";
      return false;
    }
    return true;
  }

  void on_init(const InitContext& ctx) override {
    dyn_ = ctx.dynamics;
    if (!dyn_) throw PluginError("the dds transport needs the pipeline's dynamics (for the message conversions)");
    map_grid_ = ctx.map;
    nx_ = dyn_->nx();
    nu_ = dyn_->nu();
    max_steps_ = std::max(ctx.horizon, 0) + 1;
    logger_ = ctx.logger;
    for (int i = 0; i < 3; ++i) {
      state_slot_.buffer(i).x.assign(nx_, 0.f);
      command_slot_.buffer(i).u.assign(nu_, 0.f);
      report_slot_.buffer(i).nominal.assign(static_cast<std::size_t>(max_steps_) * nx_, 0.f);
      report_slot_.buffer(i).rollouts.assign(static_cast<std::size_t>(max_rollouts_) * max_steps_ * nx_, 0.f);
    }
    scratch_x_.assign(nx_, 0.f);
    wire_u_.assign(nu_, 0.f);
    if (command_.name.empty())
      command_.name = Nav2Io::is_twist(command_type_) ? "cmd_vel"
                      : command_type_ == "wrench"     ? "command/wrench"
                                                      : "command/motor_speed";
    // Check once that the dynamics can make the command type we were asked for.
    if (!Nav2Io::is_twist(command_type_)) {
      std::vector<float> u0(nu_, 0.f);
      dyn_->nominal_control(u0.data());
      std::string why;
      bool ok;
      if (command_type_ == "wrench") { WrenchData w; ok = dyn_->command_to_wrench(u0.data(), &w, &why); }
      else { ActuatorsData a; ok = dyn_->command_to_actuators(u0.data(), &a, &why); }
      if (!ok) throw PluginError("command_type '" + command_type_ + "': " + why + " (choose the other command_type)");
    }
    auto resolve = [&](std::string* path) {
      if (!path->empty() && std::filesystem::path(*path).is_relative() && !ctx.config_dir.empty())
        *path = (std::filesystem::path(ctx.config_dir) / *path).string();
    };
    resolve(&profile_file_);
    for (std::string* s : {&security_.identity_ca, &security_.identity_certificate, &security_.private_key,
                           &security_.permissions_ca, &security_.governance, &security_.permissions})
      resolve(s);

    NodeOptions o;
    o.shared_participant = true;  // the process's participant of this domain
    o.domain_id = domain_id_;
    o.node_name = node_name_;
    o.node_namespace = namespace_;
    o.loopback_only = loopback_only_;
    o.shared_memory = shared_memory_;
    o.interfaces = interfaces_;
    o.peers = peers_;
    o.multicast = multicast_;
    o.profile_file = profile_file_;
    o.security = security_;
    std::string err;
    node_ = Node::create(o, &err);
    if (!node_) throw PluginError(err);

    ControllerLockstep::Timing timing;
    timing.timeout = lockstep_timeout_;
    timing.state_grace = lockstep_state_grace_;
    timing.resend = lockstep_resend_;
    sync_ = std::make_unique<ControllerLockstep>(timing, nullptr, [this] { ring(); });
    for (int k = 0; k < kTypeCount; ++k) undecodable_at_init_[k] = undecodable_total(k);
    odom_listener_.self = this;
    goal_listener_.self = this;
    map_listener_.self = this;
    auto need = [&](auto* e) { if (!e) throw PluginError(err); return e; };
    need(node_->make_reader<nav_msgs::msg::dds_::Odometry_PubSubType>(odom_.name, odom_.qos(), &odom_listener_, &err));
    if (!goal_.name.empty())
      need(node_->make_reader<geometry_msgs::msg::dds_::PoseStamped_PubSubType>(goal_.name, goal_.qos(), &goal_listener_, &err));
    if (!map_.name.empty())
      need(node_->make_reader<sensor_msgs::msg::dds_::PointCloud2_PubSubType>(map_.name, map_.qos(), &map_listener_, &err));
    // The controller's half of the lock-step protocol (with use_sim_time: the clock alone).
    if (use_sim_time_ || lockstep_) {
      ControllerLockstep::Topics topics;
      topics.clock = {clock_.name, clock_.qos()};
      topics.step = {step_.name, step_.qos()};
      topics.status = {sim_status_.name, sim_status_.qos()};
      if (!sync_->attach(*node_, topics, lockstep_, &err)) throw PluginError(err);
    }
    nav2_.attach(*node_, *dyn_, command_type_, command_.name, command_.qos(),
                 [this](const std::atomic<std::uint64_t>* c, const std::string& m) { log_limited(c, m); });
    if (Nav2Io::is_twist(command_type_))
      command_writer_ = nav2_.command_writer();
    else if (command_type_ == "wrench")
      command_writer_ = need(node_->make_writer<geometry_msgs::msg::dds_::WrenchStamped_PubSubType>(command_.name, command_.qos(), &err));
    else
      command_writer_ = need(node_->make_writer<actuator_msgs::msg::dds_::Actuators_PubSubType>(command_.name, command_.qos(), &err));
    if (!path_.name.empty())
      path_writer_ = need(node_->make_writer<nav_msgs::msg::dds_::Path_PubSubType>(path_.name, path_.qos(), &err));
    if (!rollouts_.name.empty() && rollouts_rate_ > 0)
      rollouts_writer_ = need(node_->make_writer<visualization_msgs::msg::dds_::MarkerArray_PubSubType>(rollouts_.name, rollouts_.qos(), &err));
    if (!diagnostics_.name.empty() && diagnostics_rate_ > 0)
      diagnostics_writer_ = need(node_->make_writer<diagnostic_msgs::msg::dds_::DiagnosticArray_PubSubType>(diagnostics_.name, diagnostics_.qos(), &err));
    {
      std::vector<float> u0(nu_, 0.f);
      dyn_->nominal_control(u0.data());
      // follow_path: paths come into the states' frame (global_frame with TF) through the TF buffer.
      ros2_.init(node_.get(), logger_, instance_name(), u0, nav2_.tf_enabled() ? nav2_.global_frame() : frame_id_,
                 nav2_.tf_enabled() ? &nav2_.tf_buffer() : nullptr);
    }
    if (!node_->announce(&err)) throw PluginError(err);
    running_.store(true);
    io_thread_ = std::thread([this] { io_loop(); });
  }

 private:
  static void declare_topic(ParameterDeclarer& p, const std::string& key, TopicParams* t, const char* def,
                            const std::string& what) {
    p.add(key + "_topic", &t->name, std::string(def)).describe(what + "; relative names get the namespace");
    p.add(key + "_reliability", &t->reliability, std::string("reliable")).choices({"reliable", "best_effort"})
        .describe("QoS reliability of " + key);
    p.add(key + "_depth", &t->depth, 10).range(1, 10000).describe("QoS keep-last depth of " + key);
  }

  // Undecodable samples per subscribed type (SafePubSubType counts them
  // process-wide; reported since this transport's init).
  enum { kOdomType, kGoalType, kMapType, kClockType, kStatusType, kTypeCount };
  static std::uint64_t undecodable_total(int k) {
    switch (k) {
      case kOdomType: return SafePubSubType<nav_msgs::msg::dds_::Odometry_PubSubType>::refused();
      case kGoalType: return SafePubSubType<geometry_msgs::msg::dds_::PoseStamped_PubSubType>::refused();
      case kMapType: return SafePubSubType<sensor_msgs::msg::dds_::PointCloud2_PubSubType>::refused();
      case kClockType: return ControllerLockstep::undecodable_clock();
      case kStatusType: return ControllerLockstep::undecodable_status();
    }
    return 0;
  }
  std::uint64_t undecodable(int k) const { return undecodable_total(k) - undecodable_at_init_[k]; }

  void log_warn(const std::string& m) const { if (logger_) logger_->warn(instance_name() + ": " + m); }
  void log_info(const std::string& m) const { if (logger_) logger_->info(instance_name() + ": " + m); }

  // ---- wake-up of the I/O thread (never blocks the control thread) ----
  void ring() {
    bell_.store(true, std::memory_order_release);
    io_cv_.notify_one();
  }

  // ---- listeners ----
  template <class Msg, class Fn>
  static void take_all(fdds::DataReader* reader, Fn&& fn) {
    Msg msg;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&msg, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) fn(msg);
    }
  }

  struct OdomListener : fdds::DataReaderListener {
    DdsTransport* self = nullptr;
    void on_data_available(fdds::DataReader* r) override {
      take_all<nav_msgs::msg::dds_::Odometry_>(r, [&](const auto& m) { self->on_odometry(m); });
    }
  };
  struct GoalListener : fdds::DataReaderListener {
    DdsTransport* self = nullptr;
    void on_data_available(fdds::DataReader* r) override {
      take_all<geometry_msgs::msg::dds_::PoseStamped_>(r, [&](const auto& m) { self->on_goal(m); });
    }
  };
  struct MapListener : fdds::DataReaderListener {
    DdsTransport* self = nullptr;
    void on_data_available(fdds::DataReader* r) override {
      take_all<sensor_msgs::msg::dds_::PointCloud2_>(r, [&](const auto& m) { self->on_map(m); });
    }
  };
  void on_odometry(const nav_msgs::msg::dds_::Odometry_& m) {
    std::lock_guard<std::mutex> lk(listener_mutex_);  // listener side only
    odom_received_.fetch_add(1);
    std::string why;
    if (!stamp_valid(m.header().stamp())) {
      count_drop(&dropped_stamp_, "odometry dropped: header.stamp.nanosec " +
                                      std::to_string(m.header().stamp().nanosec()) + " is not below 1e9");
      return;
    }
    from_wire(m, &odom_scratch_);
    if (!odometry_finite(odom_scratch_, &why) || !odometry_wire_valid(m, &why)) {
      count_drop(&dropped_nan_, "odometry dropped: " + why);
      return;
    }
    if (!position_plausible(odom_scratch_.position, &why)) {
      count_drop(&dropped_position_, "odometry dropped: " + why);
      return;
    }
    if ((!frame_id_.empty() && odom_scratch_.frame_id != frame_id_) ||
        (!child_frame_id_.empty() && odom_scratch_.child_frame_id != child_frame_id_)) {
      count_drop(&dropped_frame_, "odometry dropped: frames '" + log_text(odom_scratch_.frame_id) + "'/'" +
                                      log_text(odom_scratch_.child_frame_id) + "', expected '" + frame_id_ + "'/'" +
                                      child_frame_id_ + "' (set frame_id/child_frame_id)");
      return;
    }
    if (!nav2_.resolve_pose(&odom_scratch_, &why)) {
      count_drop(&dropped_tf_, "odometry dropped: " + log_text(why, 300));
      return;
    }
    if (nav2_.tf_enabled() && !position_plausible(odom_scratch_.position, &why)) {
      count_drop(&dropped_position_, "odometry dropped: " + why);
      return;
    }
    const double stamp = odom_scratch_.stamp.seconds();
    // A stamp far ahead of this receiver's clock would make every later
    // (correct) sample look out of order: refused.
    const bool have_clock = !(lockstep_ || use_sim_time_) || sync_->clock_count() > 0;
    if (max_future_ > 0 && have_clock && stamp > now() + max_future_) {
      count_drop(&dropped_future_, "odometry dropped: stamp " + std::to_string(stamp) + " s is " +
                                       std::to_string(stamp - now()) + " s ahead of this receiver's clock (more "
                                       "than max_future " + std::to_string(max_future_) + " s)");
      return;
    }
    if (have_stamp_ && stamp == last_accepted_stamp_) {
      dropped_duplicate_.fetch_add(1);  // a re-sent sample (lock-step peers repeat until answered)
      return;
    }
    const auto wall = std::chrono::steady_clock::now();
    if (have_stamp_ && stamp < last_accepted_stamp_) {
      // Older than the last accepted one: out of order, or the sender's clock
      // restarted. A new time line (older samples that keep increasing for
      // clock_reset_after seconds of this receiver's time, at least
      // kResetSamples of them) is accepted, counted and reported.
      if (older_run_ > 0 && stamp > older_last_) {
        ++older_run_;
      } else {
        older_run_ = 1;
        older_since_ = wall;
      }
      older_last_ = stamp;
      const double waited = std::chrono::duration<double>(wall - older_since_).count();
      if (older_run_ < kResetSamples || waited < clock_reset_after_) {
        count_drop(&dropped_order_, "odometry dropped: stamp " + std::to_string(stamp) +
                                        " s is older than the last accepted one (" +
                                        std::to_string(last_accepted_stamp_) + " s)");
        return;
      }
      clock_resets_.fetch_add(1);
      log_limited(&clock_resets_, "odometry clock went back from " + std::to_string(last_accepted_stamp_) +
                                      " s to " + std::to_string(stamp) + " s: following the new time line after " +
                                      std::to_string(older_run_) + " samples in " + std::to_string(waited) + " s");
    }
    older_run_ = 0;
    if (!dyn_->state_from_odometry(odom_scratch_, scratch_x_.data(), &why)) {
      count_drop(&dropped_convert_, "odometry dropped: " + log_text(why, 200));
      return;
    }
    have_stamp_ = true;
    last_accepted_stamp_ = stamp;
    StateBuf& b = state_slot_.back();
    b.stamp = stamp;
    b.time = (lockstep_ || use_sim_time_) ? stamp : wall_seconds();
    std::copy(scratch_x_.begin(), scratch_x_.end(), b.x.begin());
    state_slot_.publish();
    state_count_.fetch_add(1);
    sync_->on_state(stamp);
  }

  // Positions beyond max_position, or farther than map_margin outside the
  // controller's map, are not states of this vehicle.
  bool position_plausible(const std::array<double, 3>& p, std::string* why) const {
    for (int i = 0; i < 3; ++i)
      if (std::fabs(p[i]) > max_position_) {
        *why = "position (" + std::to_string(p[0]) + ", " + std::to_string(p[1]) + ", " + std::to_string(p[2]) +
               ") m is beyond max_position " + std::to_string(max_position_) + " m";
        return false;
      }
    if (map_grid_ && map_margin_ >= 0) {
      const GridGeometry& g = map_grid_->geometry();
      for (int i = 0; i < 3; ++i) {
        const double lo = g.origin[i] - map_margin_, hi = g.origin[i] + g.size[i] * g.resolution[i] + map_margin_;
        if (p[i] < lo || p[i] > hi) {
          *why = "position (" + std::to_string(p[0]) + ", " + std::to_string(p[1]) + ", " + std::to_string(p[2]) +
                 ") m is more than map_margin " + std::to_string(map_margin_) + " m outside the map";
          return false;
        }
      }
    }
    return true;
  }

  void on_goal(const geometry_msgs::msg::dds_::PoseStamped_& m) {
    goals_received_.fetch_add(1);
    const auto& p = m.pose().position();
    if (!finite_bits(p.x()) || !finite_bits(p.y()) || !finite_bits(p.z())) {
      count_drop(&goals_refused_, "goal refused: NaN or infinite position");
      return;
    }
    if (!frame_id_.empty() && m.header().frame_id() != frame_id_) {
      count_drop(&goals_refused_, "goal refused: frame '" + log_text(m.header().frame_id()) + "', expected '" +
                                      frame_id_ + "'");
      return;
    }
    std::lock_guard<std::mutex> lk(goal_mutex_);  // listener side only
    const auto& q = m.pose().orientation();
    Pose& goal = goal_slot_.back().pose;
    goal.position = {p.x(), p.y(), p.z()};
    goal.orientation = unit_quaternion(q.x(), q.y(), q.z(), q.w());
    goal_slot_.publish();
    log_info("new goal (" + std::to_string(p.x()) + ", " + std::to_string(p.y()) + ", " + std::to_string(p.z()) + ")");
  }

  void on_map(const sensor_msgs::msg::dds_::PointCloud2_& m) {
    maps_received_.fetch_add(1);
    // Expect float32 x, y, z fields.
    int ox = -1, oy = -1, oz = -1;
    for (const auto& f : m.fields()) {
      if (f.datatype() != 7 || f.count() != 1) continue;
      if (f.name() == "x") ox = static_cast<int>(f.offset());
      if (f.name() == "y") oy = static_cast<int>(f.offset());
      if (f.name() == "z") oz = static_cast<int>(f.offset());
    }
    const std::uint64_t n = static_cast<std::uint64_t>(m.width()) * m.height();
    const bool size_ok = ox >= 0 && oy >= 0 && oz >= 0 && m.point_step() >= 12 &&
                         std::max({ox, oy, oz}) + 4 <= static_cast<int>(m.point_step()) &&
                         m.row_step() == static_cast<std::uint64_t>(m.width()) * m.point_step() &&
                         m.data().size() == static_cast<std::uint64_t>(m.row_step()) * m.height() && !m.is_bigendian();
    if (!size_ok) {
      count_drop(&maps_dropped_, "map cloud dropped: needs float32 x, y, z, little endian, data size = row_step * height");
      return;
    }
    if (!map_frame_id_.empty() && m.header().frame_id() != map_frame_id_) {
      count_drop(&maps_dropped_, "map cloud dropped: frame '" + log_text(m.header().frame_id()) + "', expected '" +
                                     map_frame_id_ + "'");
      return;
    }
    std::lock_guard<std::mutex> lk(map_mutex_);
    CloudBuf& b = cloud_slot_.back();
    b.points.clear();
    for (std::uint64_t i = 0; i < n; ++i) {
      const std::uint8_t* p = m.data().data() + i * m.point_step();
      std::array<float, 3> q;
      std::memcpy(&q[0], p + ox, 4);
      std::memcpy(&q[1], p + oy, 4);
      std::memcpy(&q[2], p + oz, 4);
      if (finite_bits(q[0]) && finite_bits(q[1]) && finite_bits(q[2])) b.points.push_back(q);
    }
    cloud_slot_.publish();
  }

  // Control thread: marks the received occupied cells (no allocation once the
  // grid's change list has grown to its working size).
  void apply_map_update() {
    if (!map_grid_ || !cloud_slot_.update()) return;
    for (const auto& q : cloud_slot_.front().points) {
      int ix, iy, iz;
      if (map_grid_->world_to_index(q[0], q[1], q[2], &ix, &iy, &iz)) map_grid_->set(ix, iy, iz, Cell::kOccupied);
    }
  }

  void count_drop(std::atomic<std::uint64_t>* counter, const std::string& why) {
    counter->fetch_add(1);
    log_limited(counter, why);
  }

  // A warning about the event counted by `counter` (listener threads, not the
  // control loop): the first kLogFirst, then at most one a second per counter,
  // each with the count so far.
  void log_limited(const std::atomic<std::uint64_t>* counter, const std::string& why) {
    const std::uint64_t n = counter->load();
    const auto t = std::chrono::steady_clock::now();
    {
      std::lock_guard<std::mutex> lk(log_mutex_);
      auto it = last_log_.find(counter);
      if (n > kLogFirst && it != last_log_.end() && t - it->second < std::chrono::seconds(1)) return;
      last_log_[counter] = t;
    }
    log_warn(why + " [" + std::to_string(n) + " so far]");
  }

  // ---- the I/O thread ----
  void io_loop() {
    actuator_msgs::msg::dds_::Actuators_ act;
    geometry_msgs::msg::dds_::WrenchStamped_ wr;
    ActuatorsData ad;
    WrenchData wd;
    double last_path = -1e300, last_rollouts = -1e300, last_diag = -1e300;
    while (running_.load()) {
      {
        std::unique_lock<std::mutex> lk(io_mutex_);
        io_cv_.wait_for(lk, std::chrono::milliseconds(5), [this] { return bell_.load() || !running_.load(); });
        bell_.store(false);
      }
      const bool fresh_command = command_slot_.update();
      if (sync_->command_due(fresh_command)) {
        const CommandBuf& c = command_slot_.front();
        std::copy(c.u.begin(), c.u.end(), wire_u_.begin());
        const Stamp st = Stamp::from_seconds((lockstep_ || use_sim_time_) ? c.time : wall_seconds());
        std::string why;
        bool ok;
        if (Nav2Io::is_twist(command_type_)) {
          ok = nav2_.write_command(wire_u_.data(), st.seconds());
        } else if (command_type_ == "wrench") {
          ok = dyn_->command_to_wrench(wire_u_.data(), &wd, &why);
          wd.stamp = st;
          if (ok) { to_wire(wd, &wr); ok = command_writer_->write(&wr); }
        } else {
          ok = dyn_->command_to_actuators(wire_u_.data(), &ad, &why);
          ad.stamp = st;
          if (ok) { to_wire(ad, &act); ok = command_writer_->write(&act); }
        }
        if (ok) commands_published_.fetch_add(1);
        else if (command_errors_.fetch_add(1) < 3) log_warn("command not published: " + (why.empty() ? "write failed" : why));
      }
      sync_->send_acknowledgement();
      if (report_slot_.update()) {
        const ReportBuf& r = report_slot_.front();
        const double tw = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
        const double stamp_s = (lockstep_ || use_sim_time_) ? sync_->now() : wall_seconds();
        if (r.horizon >= 0) ros2_.on_pose(tw, dyn_->pose(r.nominal.data()).position);  // follow_path progress
        if (path_writer_ && r.horizon >= 0 && (path_rate_ <= 0 || tw - last_path >= 1.0 / path_rate_)) {
          last_path = tw;
          publish_path(r, stamp_s);
        }
        if (rollouts_writer_ && r.horizon >= 0 && tw - last_rollouts >= 1.0 / rollouts_rate_) {
          last_rollouts = tw;
          publish_rollouts(r, stamp_s);
        }
        if (diagnostics_writer_ && tw - last_diag >= 1.0 / diagnostics_rate_) {
          last_diag = tw;
          publish_diagnostics(r, stamp_s);
        }
      }
    }
  }

  // The frame of the states (and so of the published trajectories).
  std::string out_frame() const {
    if (nav2_.tf_enabled()) return nav2_.global_frame();
    return frame_id_.empty() ? "world" : frame_id_;
  }

  void publish_path(const ReportBuf& r, double stamp_s) {
    nav_msgs::msg::dds_::Path_ path;
    to_wire(Stamp::from_seconds(stamp_s), &path.header().stamp());
    path.header().frame_id(out_frame());
    OdometryData od;
    for (int t = 0; t <= r.horizon; ++t) {
      std::string why;
      if (!dyn_->odometry_from_state(r.nominal.data() + t * r.nx, &od, &why)) return;
      geometry_msgs::msg::dds_::PoseStamped_ ps;
      ps.header() = path.header();
      ps.pose().position().x(od.position[0]);
      ps.pose().position().y(od.position[1]);
      ps.pose().position().z(od.position[2]);
      ps.pose().orientation().x(od.orientation[0]);
      ps.pose().orientation().y(od.orientation[1]);
      ps.pose().orientation().z(od.orientation[2]);
      ps.pose().orientation().w(od.orientation[3]);
      path.poses().push_back(ps);
    }
    path_writer_->write(&path);
  }

  void add_line(visualization_msgs::msg::dds_::MarkerArray_* arr, const float* states, int steps, int nx, int id,
                double stamp_s, float r, float g, float b, float a) {
    visualization_msgs::msg::dds_::Marker_ mk;
    to_wire(Stamp::from_seconds(stamp_s), &mk.header().stamp());
    mk.header().frame_id(out_frame());
    mk.ns("mppi");
    mk.id(id);
    mk.type(4);    // LINE_STRIP
    mk.action(0);  // ADD
    mk.pose().orientation().w(1.0);
    mk.scale().x(id == 0 ? 0.05 : 0.01);
    mk.color().r(r);
    mk.color().g(g);
    mk.color().b(b);
    mk.color().a(a);
    for (int t = 0; t < steps; ++t) {
      const std::array<double, 3> p = dyn_->pose(states + t * nx).position;
      geometry_msgs::msg::dds_::Point_ pt;
      pt.x(p[0]);
      pt.y(p[1]);
      pt.z(p[2]);
      mk.points().push_back(pt);
    }
    arr->markers().push_back(mk);
  }

  void publish_rollouts(const ReportBuf& r, double stamp_s) {
    visualization_msgs::msg::dds_::MarkerArray_ arr;
    const int steps = r.horizon + 1;
    add_line(&arr, r.nominal.data(), steps, r.nx, 0, stamp_s, 0.1f, 0.9f, 0.1f, 1.0f);
    for (int k = 0; k < r.rollout_count; ++k)
      add_line(&arr, r.rollouts.data() + static_cast<std::size_t>(k) * steps * r.nx, steps, r.nx, k + 1, stamp_s,
               0.2f, 0.4f, 1.0f, 0.3f);
    rollouts_writer_->write(&arr);
  }

  void publish_diagnostics(const ReportBuf& r, double stamp_s) {
    diagnostic_msgs::msg::dds_::DiagnosticArray_ arr;
    to_wire(Stamp::from_seconds(stamp_s), &arr.header().stamp());
    diagnostic_msgs::msg::dds_::DiagnosticStatus_ st;
    st.level(r.failsafe ? 1 : 0);  // WARN in failsafe
    st.name(node_name_ + ": mppi controller");
    st.message(r.failsafe ? "failsafe" : "nominal");
    st.hardware_id(node_name_);
    auto kv = [&](const std::string& k, const std::string& v) {
      diagnostic_msgs::msg::dds_::KeyValue_ e;
      e.key(k);
      e.value(v);
      st.values().push_back(e);
    };
    kv("iteration", std::to_string(r.iteration));
    kv("iteration_ms", std::to_string(r.iteration_ms));
    kv("effective_sample_size", std::to_string(r.ess));
    kv("min_cost", std::to_string(r.min_cost));
    kv("mean_cost", std::to_string(r.mean_cost));
    kv("failsafe", r.failsafe ? "true" : "false");
    kv("odom_dropped", std::to_string(dropped_nan_.load() + dropped_frame_.load() + dropped_size_.load() +
                                      dropped_order_.load() + dropped_convert_.load() + dropped_stamp_.load() +
                                      dropped_future_.load() + dropped_position_.load()));
    kv("odom_dropped_stamp", std::to_string(dropped_stamp_.load() + dropped_future_.load()));
    kv("odom_clock_resets", std::to_string(clock_resets_.load()));
    kv("undecodable_odom", std::to_string(undecodable(kOdomType)));
    kv("undecodable_goal", std::to_string(undecodable(kGoalType)));
    kv("undecodable_map", std::to_string(undecodable(kMapType)));
    kv("undecodable_clock", std::to_string(undecodable(kClockType)));
    if (nav2_.tf_enabled()) {
      kv("odom_dropped_tf", std::to_string(dropped_tf_.load()));
      const std::string tf_status = nav2_.tf_status();
      kv("tf", tf_status.empty() ? "ok" : tf_status);
      if (!tf_status.empty()) st.level(2);  // ERROR: no pose, not commanding
    }
    arr.status().push_back(st);
    diagnostics_writer_->write(&arr);
  }

  void shutdown() {
    if (running_.exchange(false)) {
      io_cv_.notify_all();
      if (io_thread_.joinable()) io_thread_.join();
    }
    if (io_thread_.joinable()) io_thread_.join();
    ros2_.stop();  // its servers go before the node
    if (sync_) sync_->detach();  // its readers and writer go before the node
    nav2_.detach();
    node_.reset();  // deletes readers (listeners stop) before our members go
  }

  // parameters
  int domain_id_ = 0;
  std::string namespace_, node_name_, command_type_, profile_file_;
  TopicParams odom_, goal_, command_, path_, rollouts_, diagnostics_, clock_, map_, step_, sim_status_;
  double path_rate_ = 10, rollouts_rate_ = 2, diagnostics_rate_ = 1;
  int max_rollouts_ = 20;
  bool use_sim_time_ = false, lockstep_ = false;
  double lockstep_timeout_ = 30, lockstep_state_grace_ = 0.5, lockstep_resend_ = 0.5, wait_for_state_ = 5;
  double max_future_ = 1.0, clock_reset_after_ = 1.0, max_position_ = 1.0e5, map_margin_ = 100.0;
  std::string frame_id_, child_frame_id_, map_frame_id_;
  bool loopback_only_ = true, shared_memory_ = false, multicast_ = true;
  std::vector<std::string> interfaces_, peers_;
  SecurityOptions security_;

  // context
  const Dynamics* dyn_ = nullptr;
  VoxelGrid* map_grid_ = nullptr;  // map clouds mark it
  Logger* logger_ = nullptr;
  int nx_ = 0, nu_ = 0, max_steps_ = 1;

  // DDS
  std::unique_ptr<Node> node_;
  Ros2Node ros2_;  // after node_: stopped in shutdown() before the node goes
  std::unique_ptr<ControllerLockstep> sync_;  // after node_: goes first
  Nav2Io nav2_;  // after node_: detached in shutdown()
  OdomListener odom_listener_;
  GoalListener goal_listener_;
  MapListener map_listener_;
  fdds::DataWriter* command_writer_ = nullptr;
  fdds::DataWriter* path_writer_ = nullptr;
  fdds::DataWriter* rollouts_writer_ = nullptr;
  fdds::DataWriter* diagnostics_writer_ = nullptr;

  // handoffs
  LatestSlot<StateBuf> state_slot_;
  LatestSlot<CommandBuf> command_slot_;
  LatestSlot<ReportBuf> report_slot_;
  LatestSlot<GoalBuf> goal_slot_;
  LatestSlot<CloudBuf> cloud_slot_;
  bool have_state_ = false, fresh_pending_ = false;

  // listener-side scratch (under listener_mutex_)
  std::mutex listener_mutex_, goal_mutex_, map_mutex_;
  OdometryData odom_scratch_;
  std::vector<float> scratch_x_;
  bool have_stamp_ = false;
  double last_accepted_stamp_ = 0.0;
  static constexpr int kResetSamples = 3;
  int older_run_ = 0;            // consecutive increasing samples older than the last accepted one
  double older_last_ = 0.0;
  std::chrono::steady_clock::time_point older_since_{};
  std::uint64_t undecodable_at_init_[kTypeCount] = {};

  // rate-limited warnings (listener threads)
  static constexpr std::uint64_t kLogFirst = 3;
  std::mutex log_mutex_;
  std::map<const void*, std::chrono::steady_clock::time_point> last_log_;

  // I/O thread
  std::thread io_thread_;
  std::atomic<bool> running_{false}, bell_{false};
  std::mutex io_mutex_;
  std::condition_variable io_cv_;
  std::vector<float> wire_u_;

  // counters
  std::atomic<std::uint64_t> odom_received_{0}, state_count_{0}, dropped_nan_{0}, dropped_frame_{0},
      dropped_size_{0}, dropped_order_{0}, dropped_duplicate_{0}, dropped_convert_{0}, goals_received_{0}, goals_refused_{0},
      maps_received_{0}, maps_dropped_{0}, commands_published_{0}, command_errors_{0}, dropped_stamp_{0},
      dropped_future_{0}, dropped_position_{0}, clock_resets_{0}, dropped_tf_{0};
};

}  // namespace dds
}  // namespace mppi

MPPI_EXPORT_PLUGIN(mppi::dds::DdsTransport, kTransport, dds, "1.0.0",
                   "ROS 2-compatible DDS transport (Fast DDS): odometry in, command out, lock-step with mppi_sim");
