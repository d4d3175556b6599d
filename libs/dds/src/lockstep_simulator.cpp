// lockstep_simulator.cpp - the simulator's half of the lock-step protocol
// (see mppi/dds/lockstep.hpp).
#include <algorithm>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "actuator_msgs/msg/ActuatorsPubSubTypes.h"
#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "geometry_msgs/msg/TwistStampedPubSubTypes.h"
#include "geometry_msgs/msg/WrenchStampedPubSubTypes.h"
#include "mppi/dds/lockstep.hpp"
#include "mppi/dds/wire.hpp"
#include "nav_msgs/msg/OdometryPubSubTypes.h"
#include "rosgraph_msgs/msg/ClockPubSubTypes.h"

namespace mppi {
namespace dds {

using eprosima::fastrtps::types::ReturnCode_t;

struct SimulatorLockstep::Listeners {
  struct Command : fdds::DataReaderListener {
    SimulatorLockstep* self = nullptr;
    bool wrench = false, twist = false;
    std::vector<double> values;  // listener thread
    void on_data_available(fdds::DataReader* r) override {
      fdds::SampleInfo info;
      if (twist) {
        geometry_msgs::msg::dds_::TwistStamped_ m;
        while (r->take_next_sample(&m, &info) == ReturnCode_t::RETCODE_OK) {
          if (!info.valid_data) continue;
          const auto& l = m.twist().linear();
          const auto& a = m.twist().angular();
          values = {l.x(), l.y(), l.z(), a.x(), a.y(), a.z()};
          self->on_command(from_wire(m.header().stamp()).seconds(), values);
        }
      } else if (wrench) {
        geometry_msgs::msg::dds_::WrenchStamped_ m;
        while (r->take_next_sample(&m, &info) == ReturnCode_t::RETCODE_OK) {
          if (!info.valid_data) continue;
          WrenchData w;
          from_wire(m, &w);
          values = {w.force[0], w.force[1], w.force[2], w.torque[0], w.torque[1], w.torque[2]};
          self->on_command(w.stamp.seconds(), values);
        }
      } else {
        actuator_msgs::msg::dds_::Actuators_ m;
        while (r->take_next_sample(&m, &info) == ReturnCode_t::RETCODE_OK) {
          if (!info.valid_data) continue;
          self->on_command(from_wire(m.header().stamp()).seconds(), m.velocity());
        }
      }
    }
  };
  struct Ack : fdds::DataReaderListener {
    SimulatorLockstep* self = nullptr;
    void on_data_available(fdds::DataReader* r) override {
      rosgraph_msgs::msg::dds_::Clock_ m;
      fdds::SampleInfo info;
      while (r->take_next_sample(&m, &info) == ReturnCode_t::RETCODE_OK) {
        if (info.valid_data) self->on_acknowledgement(from_wire(m.clock()).seconds());
      }
    }
  };
  Command command;
  Ack ack;
};

SimulatorLockstep::SimulatorLockstep(const Options& options, WaitClock* clock)
    : options_(options),
      listeners_(new Listeners()),
      estimate_wire_(new nav_msgs::msg::dds_::Odometry_()),
      truth_wire_(new nav_msgs::msg::dds_::Odometry_()),
      clock_wire_(new rosgraph_msgs::msg::dds_::Clock_()) {
  if (!clock) own_clock_ = std::make_unique<SteadyWaitClock>();
  wc_ = clock ? clock : own_clock_.get();
  listeners_->command.self = this;
  listeners_->command.wrench = options.wrench;
  listeners_->command.twist = options.twist;
  listeners_->ack.self = this;
}

SimulatorLockstep::~SimulatorLockstep() { detach(); }

bool SimulatorLockstep::attach(Node& node, std::string* error) {
  detach();
  node_ = &node;
  const QosSpec q;  // ROS 2 default: reliable, volatile, keep last 10
  odom_writer_ = node.make_writer<nav_msgs::msg::dds_::Odometry_PubSubType>("odom", q, error);
  if (!odom_writer_) return false;
  truth_writer_ = node.make_writer<nav_msgs::msg::dds_::Odometry_PubSubType>("ground_truth/odom", q, error);
  if (!truth_writer_) return false;
  clock_writer_ = node.make_writer<rosgraph_msgs::msg::dds_::Clock_PubSubType>("/clock", q, error);
  if (!clock_writer_) return false;
  status_writer_ = node.make_writer<diagnostic_msgs::msg::dds_::DiagnosticArray_PubSubType>("sim/status", q, error);
  if (!status_writer_) return false;
  command_reader_ =
      options_.twist
          ? node.make_reader<geometry_msgs::msg::dds_::TwistStamped_PubSubType>(options_.twist_topic, q,
                                                                                &listeners_->command, error)
      : options_.wrench
          ? node.make_reader<geometry_msgs::msg::dds_::WrenchStamped_PubSubType>("command/wrench", q,
                                                                                 &listeners_->command, error)
          : node.make_reader<actuator_msgs::msg::dds_::Actuators_PubSubType>("command/motor_speed", q,
                                                                             &listeners_->command, error);
  if (!command_reader_) return false;
  ack_reader_ = node.make_reader<rosgraph_msgs::msg::dds_::Clock_PubSubType>("mppi/step", q, &listeners_->ack, error);
  return ack_reader_ != nullptr;
}

void SimulatorLockstep::detach() {
  if (!node_) return;
  for (fdds::DataReader* r : {command_reader_, ack_reader_})
    if (r) node_->remove(r);
  for (fdds::DataWriter* w : {odom_writer_, truth_writer_, clock_writer_, status_writer_})
    if (w) node_->remove(w);
  command_reader_ = ack_reader_ = nullptr;
  odom_writer_ = truth_writer_ = clock_writer_ = status_writer_ = nullptr;
  node_ = nullptr;
}

bool SimulatorLockstep::await_controller(const std::atomic<bool>* stop) {
  const double end = wc_->now() + options_.timeout;
  while (!(stop && stop->load())) {
    // The controller's command writer, and its readers of our odom and clock,
    // must all be matched: volatile samples written before are lost.
    if (command_reader_ && odom_writer_ && clock_writer_) {
      fdds::SubscriptionMatchedStatus st;
      command_reader_->get_subscription_matched_status(st);
      fdds::PublicationMatchedStatus po, pc;
      odom_writer_->get_publication_matched_status(po);
      clock_writer_->get_publication_matched_status(pc);
      if (st.current_count > 0 && po.current_count > 0 && pc.current_count > 0) return true;
    }
    if (wc_->now() > end) return false;
    wc_->wait(wc_->events(), 0.005);
  }
  return false;
}

void SimulatorLockstep::publish_step(double t, const OdometryData* estimate, const OdometryData* truth) {
  const Stamp st = Stamp::from_seconds(t);
  auto convert = [&](const OdometryData& in, nav_msgs::msg::dds_::Odometry_* out, const std::string& frame) {
    scratch_ = in;
    scratch_.stamp = st;
    scratch_.frame_id = frame;
    scratch_.child_frame_id = options_.child_frame_id;
    to_wire(scratch_, out);
  };
  have_estimate_ = estimate != nullptr;
  if (estimate) {
    convert(*estimate, estimate_wire_.get(), options_.frame_id);
    if (odom_writer_) odom_writer_->write(estimate_wire_.get());
  }
  if (truth) {
    convert(*truth, truth_wire_.get(),
            options_.truth_frame_id.empty() ? options_.frame_id : options_.truth_frame_id);
    if (truth_writer_) truth_writer_->write(truth_wire_.get());
  }
  to_wire(st, &clock_wire_->clock());
  if (clock_writer_) clock_writer_->write(clock_wire_.get());
}

void SimulatorLockstep::write_step() {
  if (have_estimate_ && odom_writer_) odom_writer_->write(estimate_wire_.get());
  if (clock_writer_) clock_writer_->write(clock_wire_.get());
}

SimulatorLockstep::Answer SimulatorLockstep::await_answer(double t, const std::atomic<bool>* stop,
                                                          std::vector<double>* command) {
  const double t_wire = Stamp::from_seconds(t).seconds();
  const double give_up = wc_->now() + options_.timeout;
  double next_repeat = wc_->now() + options_.repeat;
  for (;;) {
    const std::uint64_t seen = wc_->events();
    {
      std::lock_guard<std::mutex> lk(mu_);
      if (stamp_ >= t_wire - kStepEpsilon) {
        if (command) *command = values_;
        return Answer::kCommand;
      }
      if (ack_ >= t_wire - kStepEpsilon) return Answer::kAcknowledged;
    }
    if (stop && stop->load()) return Answer::kStopped;
    const double now = wc_->now();
    if (now >= next_repeat) {
      if (now > give_up) return Answer::kTimeout;
      // A volatile reader that matched our writer late ignores what was
      // written before: the step goes out again until the controller
      // answers (it drops the duplicates).
      write_step();
      ++repeats_;
      next_repeat = now + options_.repeat;
    }
    wc_->wait(seen, std::max(1e-4, next_repeat - now));
  }
}

std::uint64_t SimulatorLockstep::latest_command(std::vector<double>* command) const {
  std::lock_guard<std::mutex> lk(mu_);
  if (command && received_ > 0) *command = values_;
  return received_;
}

void SimulatorLockstep::finish(const std::string& reason) {
  if (!status_writer_) return;
  diagnostic_msgs::msg::dds_::DiagnosticArray_ arr;
  diagnostic_msgs::msg::dds_::DiagnosticStatus_ s;
  s.level(0);
  s.name(options_.status_name);
  s.message(reason);
  s.hardware_id(options_.status_name);
  diagnostic_msgs::msg::dds_::KeyValue_ kv;
  kv.key("finished");
  kv.value("true");
  s.values().push_back(kv);
  arr.status().push_back(s);
  status_writer_->write(&arr);
  status_writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
}

void SimulatorLockstep::on_command(double stamp, const std::vector<double>& values) {
  {
    std::lock_guard<std::mutex> lk(mu_);
    values_ = values;
    stamp_ = stamp;
    ++received_;
  }
  wc_->notify();
}

void SimulatorLockstep::on_acknowledgement(double t) {
  {
    std::lock_guard<std::mutex> lk(mu_);
    ack_ = std::max(ack_, t);
  }
  wc_->notify();
}

}  // namespace dds
}  // namespace mppi
