// lockstep_controller.cpp - the controller's half of the lock-step protocol
// (see mppi/dds/lockstep.hpp).
#include <algorithm>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "mppi/dds/lockstep.hpp"
#include "mppi/dds/wire.hpp"
#include "mppi/interruptible_sleep.hpp"
#include "mppi/log_text.hpp"
#include "rosgraph_msgs/msg/ClockPubSubTypes.h"

namespace mppi {
namespace dds {

namespace {
constexpr double kStopPoll = 0.05;  // [s] longest wait between two looks at stop_requested()
template <class Msg, class Fn>
void take_all(fdds::DataReader* reader, Fn&& fn) {
  Msg msg;
  fdds::SampleInfo info;
  while (reader->take_next_sample(&msg, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    if (info.valid_data) fn(msg);
  }
}
}  // namespace

struct ControllerLockstep::Listeners {
  struct Clock : fdds::DataReaderListener {
    ControllerLockstep* self = nullptr;
    void on_data_available(fdds::DataReader* r) override {
      take_all<rosgraph_msgs::msg::dds_::Clock_>(r, [&](const auto& m) {
        if (!stamp_valid(m.clock())) {  // not a time: refused, counted
          self->bad_clock_.fetch_add(1, std::memory_order_relaxed);
          return;
        }
        self->on_clock(from_wire(m.clock()).seconds());
      });
    }
  };
  struct Status : fdds::DataReaderListener {
    ControllerLockstep* self = nullptr;
    void on_data_available(fdds::DataReader* r) override {
      take_all<diagnostic_msgs::msg::dds_::DiagnosticArray_>(r, [&](const auto& m) {
        for (const auto& st : m.status())
          for (const auto& kv : st.values())
            if (kv.key() == "finished" && kv.value() == "true") self->on_finished(log_text(st.message(), 200));
      });
    }
  };
  Clock clock;
  Status status;
};

ControllerLockstep::ControllerLockstep(const Timing& timing, WaitClock* clock, std::function<void()> wake_io)
    : timing_(timing), wake_io_(std::move(wake_io)), listeners_(new Listeners()) {
  if (!clock) own_clock_ = std::make_unique<SteadyWaitClock>();
  wc_ = clock ? clock : own_clock_.get();
  listeners_->clock.self = this;
  listeners_->status.self = this;
}

ControllerLockstep::~ControllerLockstep() { detach(); }

bool ControllerLockstep::attach(Node& node, const Topics& topics, bool lockstep, std::string* error) {
  detach();
  node_ = &node;
  topics_ = topics;
  if (!topics.clock.name.empty()) {
    clock_reader_ = node.make_reader<rosgraph_msgs::msg::dds_::Clock_PubSubType>(topics.clock.name, topics.clock.qos,
                                                                                 &listeners_->clock, error);
    if (!clock_reader_) return false;
  }
  if (lockstep && !topics.status.name.empty()) {
    status_reader_ = node.make_reader<diagnostic_msgs::msg::dds_::DiagnosticArray_PubSubType>(
        topics.status.name, topics.status.qos, &listeners_->status, error);
    if (!status_reader_) return false;
  }
  acks_enabled_ = lockstep && !topics.step.name.empty();
  if (acks_enabled_) {
    step_writer_ = node.make_writer<rosgraph_msgs::msg::dds_::Clock_PubSubType>(topics.step.name, topics.step.qos, error);
    if (!step_writer_) return false;
  }
  return true;
}

void ControllerLockstep::detach() {
  if (!node_) return;
  if (clock_reader_) node_->remove(clock_reader_);
  if (status_reader_) node_->remove(status_reader_);
  if (step_writer_) node_->remove(step_writer_);
  clock_reader_ = status_reader_ = nullptr;
  step_writer_ = nullptr;
  node_ = nullptr;
}

std::uint64_t ControllerLockstep::undecodable_clock() {
  return SafePubSubType<rosgraph_msgs::msg::dds_::Clock_PubSubType>::refused();
}
std::uint64_t ControllerLockstep::undecodable_status() {
  return SafePubSubType<diagnostic_msgs::msg::dds_::DiagnosticArray_PubSubType>::refused();
}

void ControllerLockstep::on_clock(double t) {
  if (t > clock_.load()) clock_.store(t, std::memory_order_release);
  clock_count_.fetch_add(1);
  wc_->notify();
}

void ControllerLockstep::on_state(double stamp) {
  last_stamp_.store(stamp, std::memory_order_release);
  wc_->notify();
}

void ControllerLockstep::on_finished(const std::string& reason) {
  {
    std::lock_guard<std::mutex> lk(reason_mutex_);
    reason_ = reason;
  }
  finished_.store(true);
  wc_->notify();
}

bool ControllerLockstep::await_simulator(const std::function<bool()>& have_state, fdds::DataWriter* command_writer) {
  const double deadline = wc_->now() + timing_.timeout;
  const double poll = 0.002;
  while (wc_->now() < deadline && !stop_requested()) {
    const std::uint64_t seen = wc_->events();
    if (have_state() && clock_count_.load() > 0) break;
    wc_->wait(seen, poll);
  }
  // The simulator waits for our first command: our command writer must know
  // its reader before that command goes out.
  while (command_writer && wc_->now() < deadline && !stop_requested()) {
    fdds::PublicationMatchedStatus st;
    command_writer->get_publication_matched_status(st);
    if (st.current_count > 0) break;
    wc_->wait(wc_->events(), poll);
  }
  if (clock_count_.load() == 0) {
    failed_.store(true);
    return false;
  }
  return true;
}

void ControllerLockstep::advance_to(double t) {
  if (!command_since_advance_) {
    // No command for this step (failsafe "stop"): tell the simulator we are done with it.
    ack_time_.store(clock_.load());
    ack_pending_.store(true);
    ring();
  }
  command_since_advance_ = false;
  const double start = wc_->now();
  const double deadline = start + timing_.timeout;
  // 1) the simulator's clock reaches t. Every timing.resend seconds without
  //    progress the last command (or acknowledgement) goes out again, in case
  //    it was lost while the peers were still matching; the simulator takes
  //    the newest command stamped for its step, so a duplicate is harmless.
  double next_resend = start + timing_.resend;
  for (;;) {
    const std::uint64_t seen = wc_->events();
    if (clock_.load(std::memory_order_acquire) >= t - kStepEpsilon) break;
    const double now_w = wc_->now();
    if (stop_requested()) return;  // a signal: the executive ends the run
    if (finished_.load() || now_w > deadline) {
      if (!finished_.load()) failed_.store(true);
      return;
    }
    if (now_w > next_resend) {
      resend_.store(true);
      ring();
      next_resend = now_w + timing_.resend;
    }
    wc_->wait(seen, std::max(1e-4, std::min({next_resend, deadline, now_w + kStopPoll}) - now_w));
  }
  // 2) the odometry for that time (bounded grace: a dropped state is the failsafe's business)
  const double grace = wc_->now() + timing_.state_grace;
  for (;;) {
    const std::uint64_t seen = wc_->events();
    if (last_stamp_.load(std::memory_order_acquire) >= clock_.load() - kStepEpsilon) return;
    const double now_w = wc_->now();
    if (now_w > grace || finished_.load() || stop_requested()) return;
    wc_->wait(seen, std::max(1e-4, std::min(grace, now_w + kStopPoll) - now_w));
  }
}

bool ControllerLockstep::finished(std::string* reason) const {
  if (finished_.load()) {
    if (reason) {
      std::lock_guard<std::mutex> lk(reason_mutex_);
      *reason = reason_.empty() ? "simulator finished" : reason_;
    }
    return true;
  }
  if (failed_.load()) {
    if (reason) *reason = "error: lock-step: the simulator's clock stopped (timeout " +
                          std::to_string(timing_.timeout) + " s)";
    return true;
  }
  return false;
}

bool ControllerLockstep::command_due(bool fresh_command) {
  const bool resend = resend_.exchange(false);
  if (fresh_command) {
    have_command_ = true;
    last_was_ack_ = false;
  }
  if (resend && last_was_ack_) ack_pending_.store(true);
  return fresh_command || (resend && have_command_ && !last_was_ack_);
}

bool ControllerLockstep::acknowledgement_due(double* t) {
  if (!ack_pending_.exchange(false) || !acks_enabled_) return false;
  *t = ack_time_.load();
  last_was_ack_ = true;
  return true;
}

void ControllerLockstep::send_acknowledgement() {
  double t;
  if (!acknowledgement_due(&t) || !step_writer_) return;
  rosgraph_msgs::msg::dds_::Clock_ ck;
  to_wire(Stamp::from_seconds(t), &ck.clock());
  step_writer_->write(&ck);
}

}  // namespace dds
}  // namespace mppi
