// sim_link.cpp - see mppi/px4/sim_link.hpp.
#include "mppi/px4/sim_link.hpp"

#include <chrono>
#include <cmath>
#include <thread>

#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fmt/format.h>

#include "mppi/interruptible_sleep.hpp"
#include "mppi/px4/wire.hpp"

namespace mppi {
namespace px4 {
namespace {
namespace msg = px4_msgs::msg::dds_;

template <class Msg, class Fn>
void take_all(fdds::DataReader* reader, Fn&& fn) {
  Msg m;
  fdds::SampleInfo info;
  while (reader->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
    if (info.valid_data) fn(m);
}
}  // namespace

struct SimLink::Listeners {
  struct Hb : fdds::DataReaderListener {
    SimLink* s;
    void on_data_available(fdds::DataReader* r) override {
      take_all<msg::OffboardControlMode_>(r, [&](const auto& m) {
        ControlModeFlags f;
        from_wire(m, &f);
        s->on_heartbeat(m.timestamp(), f);
      });
    }
  } hb;
  struct Thrust : fdds::DataReaderListener {
    SimLink* s;
    void on_data_available(fdds::DataReader* r) override {
      take_all<msg::VehicleThrustSetpoint_>(r, [&](const auto& m) { s->on_thrust(m.timestamp(), m.xyz()); });
    }
  } thrust;
  struct Torque : fdds::DataReaderListener {
    SimLink* s;
    void on_data_available(fdds::DataReader* r) override {
      take_all<msg::VehicleTorqueSetpoint_>(r, [&](const auto& m) { s->on_torque(m.timestamp(), m.xyz()); });
    }
  } torque;
  struct Rates : fdds::DataReaderListener {
    SimLink* s;
    void on_data_available(fdds::DataReader* r) override {
      take_all<msg::VehicleRatesSetpoint_>(r, [&](const auto& m) {
        s->on_rates(m.timestamp(), {m.roll(), m.pitch(), m.yaw()}, m.thrust_body());
      });
    }
  } rates;
  struct Motors : fdds::DataReaderListener {
    SimLink* s;
    void on_data_available(fdds::DataReader* r) override {
      take_all<msg::ActuatorMotors_>(r, [&](const auto& m) { s->on_motors(m.timestamp(), m.control()); });
    }
  } motors;
  struct Cmd : fdds::DataReaderListener {
    SimLink* s;
    void on_data_available(fdds::DataReader* r) override {
      take_all<msg::VehicleCommand_>(r, [&](const auto& m) {
        s->on_command(m.timestamp(), m.command(), m.param1(), m.param2());
      });
    }
  } cmd;
};

SimLink::SimLink(const SimLinkOptions& options, const VehicleLimits& limits, Logger& log)
    : opt_(options), lim_(limits), log_(log), vehicle_(options.vehicle) {}

SimLink::~SimLink() {
  stop_repeater();
  detach();
}

// While a step waits for its answer, its odometry and status go out again
// every `repeat` seconds: a reader that matched PX4's writer late has missed
// them (the controller drops the duplicates by their timestamp).
void SimLink::start_repeater() {
  repeater_ = std::thread([this] {
    std::unique_lock<std::mutex> lk(repeat_mu_);
    while (!repeater_stop_) {
      repeat_cv_.wait_for(lk, std::chrono::duration<double>(opt_.repeat / 4));
      if (repeater_stop_ || !waiting_ ||
          std::chrono::steady_clock::now() - waiting_since_ < std::chrono::duration<double>(opt_.repeat))
        continue;
      waiting_since_ = std::chrono::steady_clock::now();
      if (have_odom_wire_) odom_writer_->write(odom_wire_.get());
      status_writer_->write(status_wire_.get());
      ++repeats_;
    }
  });
}

void SimLink::stop_repeater() {
  {
    std::lock_guard<std::mutex> lk(repeat_mu_);
    repeater_stop_ = true;
  }
  repeat_cv_.notify_all();
  if (repeater_.joinable()) repeater_.join();
}

bool SimLink::attach(dds::Node& node, std::string* error) {
  node_ = &node;
  listeners_ = std::make_unique<Listeners>();
  listeners_->hb.s = listeners_->thrust.s = listeners_->torque.s = listeners_->rates.s = listeners_->motors.s =
      listeners_->cmd.s = this;
  const std::string& ns = opt_.px4_namespace;
  // PX4's readers: best effort, volatile.
  dds::QosSpec in;
  in.reliable = false;
  in.depth = 10;
  odom_writer_ = node.make_writer_raw(topic(ns, "fmu/out/vehicle_odometry"),
                                      new dds::SafePubSubType<msg::VehicleOdometry_PubSubType>(), px4_writer_qos(), error);
  status_writer_ = odom_writer_ ? node.make_writer_raw(topic(ns, "fmu/out/vehicle_status_v1"),
                                                       new dds::SafePubSubType<msg::VehicleStatus_PubSubType>(),
                                                       px4_writer_qos(), error)
                                : nullptr;
  ack_writer_ = status_writer_ ? node.make_writer_raw(topic(ns, "fmu/out/vehicle_command_ack"),
                                                      new dds::SafePubSubType<msg::VehicleCommandAck_PubSubType>(),
                                                      px4_writer_qos(), error)
                               : nullptr;
  if (!ack_writer_) return false;
  hb_reader_ = node.make_reader_raw(topic(ns, "fmu/in/offboard_control_mode"),
                                    new dds::SafePubSubType<msg::OffboardControlMode_PubSubType>(), in, &listeners_->hb, error);
  thrust_reader_ = node.make_reader_raw(topic(ns, "fmu/in/vehicle_thrust_setpoint"),
                                        new dds::SafePubSubType<msg::VehicleThrustSetpoint_PubSubType>(), in,
                                        &listeners_->thrust, error);
  torque_reader_ = node.make_reader_raw(topic(ns, "fmu/in/vehicle_torque_setpoint"),
                                        new dds::SafePubSubType<msg::VehicleTorqueSetpoint_PubSubType>(), in,
                                        &listeners_->torque, error);
  rates_reader_ = node.make_reader_raw(topic(ns, "fmu/in/vehicle_rates_setpoint"),
                                       new dds::SafePubSubType<msg::VehicleRatesSetpoint_PubSubType>(), in,
                                       &listeners_->rates, error);
  motors_reader_ = node.make_reader_raw(topic(ns, "fmu/in/actuator_motors"),
                                        new dds::SafePubSubType<msg::ActuatorMotors_PubSubType>(), in,
                                        &listeners_->motors, error);
  command_reader_ = node.make_reader_raw(topic(ns, "fmu/in/vehicle_command"),
                                         new dds::SafePubSubType<msg::VehicleCommand_PubSubType>(), in,
                                         &listeners_->cmd, error);
  if (!(hb_reader_ && thrust_reader_ && torque_reader_ && rates_reader_ && motors_reader_ && command_reader_))
    return false;
  odom_wire_ = std::make_unique<msg::VehicleOdometry_>();
  status_wire_ = std::make_unique<msg::VehicleStatus_>();
  start_repeater();
  return true;
}

void SimLink::detach() {
  stop_repeater();
  if (!node_) return;
  for (fdds::DataReader* r : {hb_reader_, thrust_reader_, torque_reader_, rates_reader_, motors_reader_, command_reader_})
    if (r) node_->remove(r);
  for (fdds::DataWriter* w : {odom_writer_, status_writer_, ack_writer_})
    if (w) node_->remove(w);
  hb_reader_ = thrust_reader_ = torque_reader_ = rates_reader_ = motors_reader_ = command_reader_ = nullptr;
  odom_writer_ = status_writer_ = ack_writer_ = nullptr;
  node_ = nullptr;
}

bool SimLink::await_controller(const std::atomic<bool>& stop) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(opt_.match_timeout);
  while (std::chrono::steady_clock::now() < deadline && !stop.load()) {
    fdds::PublicationMatchedStatus pw;
    fdds::SubscriptionMatchedStatus sr;
    odom_writer_->get_publication_matched_status(pw);
    hb_reader_->get_subscription_matched_status(sr);
    if (pw.current_count > 0 && sr.current_count > 0) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

void SimLink::publish_status(double t) {
  std::lock_guard<std::mutex> lk(repeat_mu_);
  to_wire(vehicle_.status(), to_us(t), status_wire_.get());
  status_writer_->write(status_wire_.get());
  last_status_ = t;
  status_dirty_ = false;
}

void SimLink::publish(double t, const OdometryData* estimate) {
  {
    std::lock_guard<std::mutex> lk(repeat_mu_);
    have_odom_wire_ = estimate != nullptr;
    if (estimate) {
      Odometry o;
      odometry_from_ros(*estimate, to_us(t), opt_.velocity_frame, &o);
      to_wire(o, odom_wire_.get());
      odom_writer_->write(odom_wire_.get());
    }
  }
  if (status_dirty_ || t - last_status_ >= 1.0 / opt_.status_rate - 1e-9) publish_status(t);
  std::lock_guard<std::mutex> lk(repeat_mu_);
  waiting_ = true;
  waiting_since_ = std::chrono::steady_clock::now();
}

void SimLink::on_heartbeat(std::uint64_t ts, const ControlModeFlags& f) {
  std::lock_guard<std::mutex> lk(mu_);
  heartbeats_.push_back({ts, f});
}
void SimLink::on_command(std::uint64_t ts, std::uint32_t command, float p1, float p2) {
  std::lock_guard<std::mutex> lk(mu_);
  commands_.push_back({ts, command, p1, p2});
}
void SimLink::on_thrust(std::uint64_t ts, const std::array<float, 3>& xyz) {
  std::lock_guard<std::mutex> lk(mu_);
  thrust_ts_ = ts;
  thrust_ = xyz;
  ++setpoints_received_;
}
void SimLink::on_torque(std::uint64_t ts, const std::array<float, 3>& xyz) {
  std::lock_guard<std::mutex> lk(mu_);
  torque_ts_ = ts;
  torque_ = xyz;
}
void SimLink::on_rates(std::uint64_t ts, const Vec3& frd, const std::array<float, 3>& thrust) {
  std::lock_guard<std::mutex> lk(mu_);
  rates_ts_ = ts;
  rates_ = frd;
  rates_thrust_ = thrust;
  ++setpoints_received_;
}
void SimLink::on_motors(std::uint64_t ts, const std::array<float, 12>& control) {
  std::lock_guard<std::mutex> lk(mu_);
  motors_ts_ = ts;
  motors_ = control;
  ++setpoints_received_;
}

bool SimLink::command_for(double t, const Vec3& rates_flu, bool* wrench, std::vector<double>* target) {
  {
    std::lock_guard<std::mutex> lk(repeat_mu_);
    waiting_ = false;
  }
  std::vector<Heartbeat> hbs;
  std::vector<Command> cmds;
  std::uint64_t received;
  {
    std::lock_guard<std::mutex> lk(mu_);
    hbs.swap(heartbeats_);
    cmds.swap(commands_);
    received = setpoints_received_;
  }
  for (const Heartbeat& h : hbs) vehicle_.on_heartbeat(to_seconds(h.ts), h.f);
  for (const Command& c : cmds) {
    const Status before = vehicle_.status();
    const std::uint8_t result = vehicle_.on_command(t, c.command, c.p1, c.p2);
    ++commands_handled_;
    msg::VehicleCommandAck_ ack;
    ack.timestamp(to_us(t));
    ack.command(c.command);
    ack.result(result);
    ack.target_system(1);
    ack.target_component(1);
    ack.from_external(true);
    ack_writer_->write(&ack);
    log_.info(fmt::format("px4 sim: t={:.3f} s vehicle command {} ({}, {}): result {}", t, c.command, c.p1, c.p2,
                          static_cast<int>(result)));
    const Status& after = vehicle_.status();
    if (after.arming_state != before.arming_state || after.nav_state != before.nav_state) status_dirty_ = true;
  }
  const std::string change = vehicle_.step(t);
  if (!change.empty()) {
    log_.warn("px4 sim: t=" + fmt::format("{:.3f}", t) + " s " + change);
    status_dirty_ = true;
  }
  SetpointKind kind = SetpointKind::kThrustTorque;
  bool accepted = false;
  for (SetpointKind k : {SetpointKind::kThrustTorque, SetpointKind::kBodyRates, SetpointKind::kActuatorMotors})
    if (vehicle_.accepts(k, t)) {
      kind = k;
      accepted = true;
    }
  if (!accepted) {
    refused_ += received - refused_seen_;  // setpoints PX4 would not use (no Offboard, no heartbeat, another stream)
    refused_seen_ = received;
    return false;
  }
  refused_seen_ = received;
  ++offboard_steps_;
  // The step's setpoint left the controller before its answer; wait a little if it is still on its way.
  const std::uint64_t t_us = to_us(t);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(opt_.setpoint_wait);
  for (;;) {
    bool have, any;
    {
      std::lock_guard<std::mutex> lk(mu_);
      switch (kind) {
        case SetpointKind::kThrustTorque:
          have = thrust_ts_ >= t_us && torque_ts_ >= t_us;
          any = thrust_ts_ > 0 && torque_ts_ > 0;
          break;
        case SetpointKind::kBodyRates: have = rates_ts_ >= t_us; any = rates_ts_ > 0; break;
        default: have = motors_ts_ >= t_us; any = motors_ts_ > 0; break;
      }
      std::uint64_t newest = 0;
      switch (kind) {
        case SetpointKind::kThrustTorque: newest = std::min(thrust_ts_, torque_ts_); break;
        case SetpointKind::kBodyRates: newest = rates_ts_; break;
        default: newest = motors_ts_; break;
      }
      const bool stopped = newest > 0 && to_seconds(t_us) - to_seconds(newest) > 2.5 * opt_.step_period;
      if (have || stopped || std::chrono::steady_clock::now() > deadline) {
        if (!have && !stopped) ++late_;  // waited for it in vain
        if (!any) return false;
        switch (kind) {
          case SetpointKind::kThrustTorque: {
            const WrenchData w = denormalise_wrench(thrust_, torque_, lim_);
            *wrench = true;
            *target = {w.force[0], w.force[1], w.force[2], w.torque[0], w.torque[1], w.torque[2]};
            break;
          }
          case SetpointKind::kBodyRates: {
            // PX4's rate controller, reduced to a proportional term on the body-rate error (FRD).
            const Vec3 now_frd = flu_to_frd(rates_flu);
            std::array<float, 3> tq;
            for (int i = 0; i < 3; ++i)
              tq[i] = static_cast<float>(std::max(-1.0, std::min(1.0, opt_.rate_gain * (rates_[i] - now_frd[i]))));
            const WrenchData w = denormalise_wrench(rates_thrust_, tq, lim_);
            *wrench = true;
            *target = {w.force[0], w.force[1], w.force[2], w.torque[0], w.torque[1], w.torque[2]};
            break;
          }
          default:
            *wrench = false;
            *target = rotor_speeds_from_motors(motors_, lim_);
            break;
        }
        ++applied_;
        return true;
      }
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
}

std::vector<Metric> SimLink::metrics() const {
  auto d = [](std::uint64_t v) { return static_cast<double>(v); };
  std::uint64_t repeats;
  {
    std::lock_guard<std::mutex> lk(repeat_mu_);
    repeats = repeats_;
  }
  return {{"px4_sim_heartbeats", d(vehicle_.heartbeats())},
          {"px4_sim_max_heartbeat_gap", vehicle_.max_heartbeat_gap()},
          {"px4_sim_offboard_steps", d(offboard_steps_)},
          {"px4_sim_setpoints_applied", d(applied_)},
          {"px4_sim_setpoints_refused", d(refused_)},
          {"px4_sim_setpoints_late", d(late_)},
          {"px4_sim_vehicle_commands", d(commands_handled_)},
          {"px4_sim_offboard_losses", d(vehicle_.offboard_losses())},
          {"px4_sim_odometry_repeats", d(repeats)},
          {"px4_sim_armed", vehicle_.armed() ? 1.0 : 0.0}};
}

dds::SimulatorLoopResult run_px4_simulator_loop(Transport& sim, const Dynamics& dyn, ReferenceProvider* reference,
                                                dds::SimulatorLockstep& link, SimLink& px4,
                                                const dds::SimulatorLoopOptions& options, Logger& log,
                                                const std::atomic<bool>& stop, std::vector<Metric>* px4_metrics) {
  dds::SimulatorLoopResult r;
  const double period = 1.0 / options.rate;
  const int domain = link.node() ? link.node()->options().domain_id : 0;
  std::vector<float> u(dyn.nu(), 0.f), hold(dyn.nu(), 0.f);
  dyn.nominal_control(hold.data());
  u = hold;
  try {
    sim.start();
    if (!options.quiet)
      log.info(fmt::format("{}: PX4 vehicle on domain {}, lock-step at {} Hz; waiting for the px4 transport",
                           options.name, domain, options.rate));
    if (!px4.await_controller(stop)) log.warn(options.name + ": no px4 controller matched yet; starting anyway");
    double t = sim.now();
    const double t0 = t;
    OdometryData estimate, truth;
    std::vector<double> values, target;
    std::string why;
    while (!stop.load()) {
      const StateSample s = sim.latest_state();
      bool have_estimate = false, have_truth = false;
      if (s.x) {
        if (reference) {
          ReferenceInput in;
          in.time = t;
          in.state = s.x;
          in.pose = dyn.pose(s.x);
          reference->update(in);
        }
        have_estimate = dyn.odometry_from_state(s.x, &estimate, &why);
      }
      if (const float* xt = sim.true_state()) have_truth = dyn.odometry_from_state(xt, &truth, &why);
      px4.publish(t, have_estimate ? &estimate : nullptr);
      link.publish_step(t, nullptr, have_truth ? &truth : nullptr);
      const dds::SimulatorLockstep::Answer a = link.await_answer(t, &stop, &values);
      if (a == dds::SimulatorLockstep::Answer::kTimeout) {
        ++r.timeouts;
        r.stop_reason = fmt::format("error: lock-step: no answer for t={:.3f} s within {} s (is the controller running "
                                    "with transport px4, lockstep: true, domain_id {}?)",
                                    t, link.options().timeout, domain);
        r.ok = false;
        break;
      }
      bool wrench = true;
      const Vec3 rates = have_truth ? truth.angular_velocity : Vec3{0, 0, 0};
      if (px4.command_for(t, rates, &wrench, &target)) {
        ++r.applied;
        std::vector<float> un = u;
        const double res = dds::invert_command(dyn, wrench, target, &un);
        if (std::isfinite(res) && res < 1e-3) {
          r.worst_residual = std::max(r.worst_residual, res);
          u = un;
        } else {
          ++r.rejected;
          if (r.rejected <= 3)
            log.warn(fmt::format("{}: setpoint at t={:.3f} s cannot be applied (residual {:.3g})", options.name, t, res));
        }
      } else {
        u = hold;  // not in Offboard (or no setpoint yet): the vehicle holds the nominal control
      }
      CommandOut c;
      c.time = t;
      c.u = u.data();
      sim.send_command(c);
      IterationReport rep;
      rep.iteration = r.steps;
      rep.time = t - t0;
      rep.reference = reference ? &reference->current() : nullptr;
      sim.report(rep);
      ++r.steps;
      std::string reason;
      if (sim.finished(&reason)) { r.stop_reason = reason; break; }
      if (options.duration > 0 && t - t0 >= options.duration - 1e-9) { r.stop_reason = "duration"; break; }
      t = t0 + static_cast<double>(r.steps) * period;
      sim.advance_to(t);
    }
    if (stop.load() && r.stop_reason.empty()) r.stop_reason = "signal";
  } catch (const std::exception& e) {
    r.ok = false;
    r.stop_reason = std::string("error: ") + e.what();
  }
  link.finish(r.stop_reason);
  r.repeats = link.repeats();
  if (px4_metrics) *px4_metrics = px4.metrics();
  return r;
}

}  // namespace px4
}  // namespace mppi
