// mppi_dds's pieces where they can fail: the two halves of the lock-step
// protocol on a fake clock (every wait, re-send, repeat and timeout, no wall
// time spent), the two halves stepping together over loopback DDS, the
// command inversion, and the participant shared per process and domain.
// Each DDS test has its own domain id; loopback only.
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <thread>

#include "actuator_msgs/msg/ActuatorsPubSubTypes.h"
#include "dds_test_util.hpp"
#include "mppi/dds/lockstep.hpp"
#include "mppi/dds/simulator_loop.hpp"
#include "mppi/interruptible_sleep.hpp"
#include "nav_msgs/msg/OdometryPubSubTypes.h"
#include "rmw_dds_common/msg/ParticipantEntitiesInfoPubSubTypes.h"
#include "rosgraph_msgs/msg/ClockPubSubTypes.h"

using namespace mppi_test;
using mppi::dds::ControllerLockstep;
using mppi::dds::QosSpec;
using mppi::dds::SimulatorLockstep;

namespace {

/// Time moves only when someone waits; scheduled inputs run when their time comes.
class FakeClock : public mppi::dds::WaitClock {
 public:
  double now() override { return t_; }
  std::uint64_t events() const override { return events_; }
  void wait(std::uint64_t seen, double seconds) override {
    ++waits;
    if (events_ != seen) return;
    const double until = t_ + seconds;
    if (!schedule_.empty() && schedule_.begin()->first <= until) {
      auto it = schedule_.begin();
      t_ = std::max(t_, it->first);
      auto fn = it->second;
      schedule_.erase(it);
      fn();
      return;
    }
    t_ = until;
  }
  void notify() override { ++events_; }
  /// Runs fn when the clock reaches t (inside a wait).
  void at(double t, std::function<void()> fn) { schedule_.emplace(t, std::move(fn)); }
  std::uint64_t waits = 0;

 private:
  double t_ = 0.0;
  std::uint64_t events_ = 0;
  std::multimap<double, std::function<void()>> schedule_;
};

ControllerLockstep::Timing timing() {
  ControllerLockstep::Timing t;
  t.timeout = 30.0;
  t.state_grace = 0.5;
  t.resend = 0.5;
  return t;
}

/// A controller half on a fake clock whose I/O side runs inline: counts the
/// commands it would (re-)send and the acknowledgements with their times.
struct FakeController {
  FakeClock clock;
  int commands = 0;
  std::vector<double> acks;
  ControllerLockstep sync{timing(), &clock, [this] { io(); }};
  void io(bool fresh = false) {
    if (sync.command_due(fresh)) ++commands;
    double t;
    if (sync.acknowledgement_due(&t)) acks.push_back(t);
  }
  /// The simulator's step at `at` (fake wall seconds): clock t and, after `state_delay`, the odometry.
  void step_at(double at, double t, double state_delay = 0.01) {
    clock.at(at, [this, t] { sync.on_clock(t); });
    if (state_delay >= 0) clock.at(at + state_delay, [this, t] { sync.on_state(t); });
  }
};

}  // namespace

TEST(Lockstep, ControllerWaitsForTheClockAndTheStepsState) {
  FakeController c;
  c.sync.on_clock(0.0);
  c.sync.on_state(0.0);
  c.sync.command_sent();
  c.io(true);
  EXPECT_EQ(c.commands, 1);
  c.step_at(0.1, 0.02, 0.05);
  c.sync.advance_to(0.02);
  EXPECT_DOUBLE_EQ(c.clock.now(), 0.15) << "returns when the odometry of the new step arrived";
  EXPECT_DOUBLE_EQ(c.sync.now(), 0.02);
  EXPECT_TRUE(c.acks.empty()) << "a step with a command is not acknowledged";
  EXPECT_EQ(c.commands, 1) << "no re-send within lockstep_resend";
  std::string why;
  EXPECT_FALSE(c.sync.finished(&why)) << why;
  // The clock never goes back; every sample counts.
  c.sync.on_clock(0.01);
  EXPECT_DOUBLE_EQ(c.sync.now(), 0.02);
  EXPECT_EQ(c.sync.clock_count(), 3u);
}

TEST(Lockstep, ControllerAcknowledgesAStepWithoutCommand) {
  FakeController c;
  c.sync.on_clock(0.5);
  c.sync.on_state(0.5);
  c.step_at(0.2, 0.52);
  c.sync.advance_to(0.52);  // no command_sent() for the step at 0.5
  ASSERT_EQ(c.acks.size(), 1u);
  EXPECT_DOUBLE_EQ(c.acks[0], 0.5) << "the acknowledgement names the step it ends";
  EXPECT_EQ(c.commands, 0);
  // The next step has its command: no acknowledgement.
  c.sync.command_sent();
  c.io(true);
  c.step_at(0.4, 0.54);
  c.sync.advance_to(0.54);
  EXPECT_EQ(c.acks.size(), 1u);
  EXPECT_EQ(c.commands, 1);
}

TEST(Lockstep, ControllerResendsItsLastAnswerWhileWaiting) {
  FakeController c;
  c.sync.on_clock(0.0);
  c.sync.command_sent();
  c.io(true);
  c.step_at(1.7, 0.02);
  c.sync.advance_to(0.02);
  EXPECT_EQ(c.commands, 1 + 3) << "re-sent after 0.5, 1.0 and 1.5 s without the next clock";
  EXPECT_TRUE(c.acks.empty());
  // A step without a command: the acknowledgement is what goes out again.
  c.step_at(2.0 + 1.2, 0.04);
  c.sync.advance_to(0.04);
  EXPECT_EQ(c.commands, 4) << "the command of an acknowledged step is not re-sent";
  ASSERT_EQ(c.acks.size(), 1u + 2u) << "acknowledged, then again after 0.5 and 1.0 s";
  for (double t : c.acks) EXPECT_DOUBLE_EQ(t, 0.02);
}

TEST(Lockstep, ControllerFailsWhenTheClockStops) {
  FakeController c;
  c.sync.on_clock(1.0);
  c.sync.command_sent();
  c.sync.advance_to(1.02);
  EXPECT_GE(c.clock.now(), 30.0);
  EXPECT_LT(c.clock.now(), 30.01);
  EXPECT_TRUE(c.sync.failed());
  std::string why;
  ASSERT_TRUE(c.sync.finished(&why));
  EXPECT_EQ(why, "error: lock-step: the simulator's clock stopped (timeout 30.000000 s)");
  EXPECT_LT(c.clock.waits, 1000u) << "waits sleep until the next deadline, they do not spin";
}

// A signal (the executive's handler sets mppi::stop_requested()) ends the
// wait for a stopped clock within a poll, without failing the run.
TEST(Lockstep, ControllerStopsWaitingOnASignal) {
  FakeController c;
  c.sync.on_clock(1.0);
  c.sync.command_sent();
  c.clock.at(2.0, [] { mppi::set_stop_requested(true); });
  c.sync.advance_to(1.02);
  mppi::set_stop_requested(false);
  EXPECT_GE(c.clock.now(), 2.0);
  EXPECT_LT(c.clock.now(), 2.1);
  EXPECT_FALSE(c.sync.failed());
}

TEST(Lockstep, ControllerGoesOnWithoutTheStepsStateAfterTheGrace) {
  FakeController c;
  c.sync.on_clock(0.0);
  c.sync.command_sent();
  c.step_at(0.1, 0.02, -1);  // the clock, no odometry
  c.sync.advance_to(0.02);
  EXPECT_NEAR(c.clock.now(), 0.1 + 0.5, 1e-3) << "lockstep_state_grace after the clock";
  EXPECT_FALSE(c.sync.failed()) << "a missing state is the failsafe's business";
}

TEST(Lockstep, ControllerStopsWaitingWhenTheSimulatorFinished) {
  FakeController c;
  c.sync.on_clock(0.0);
  c.sync.command_sent();
  c.clock.at(1.0, [&] { c.sync.on_finished("mission complete"); });
  c.sync.advance_to(0.02);
  EXPECT_DOUBLE_EQ(c.clock.now(), 1.0);
  EXPECT_FALSE(c.sync.failed());
  std::string why;
  ASSERT_TRUE(c.sync.finished(&why));
  EXPECT_EQ(why, "mission complete");
  FakeController d;
  d.sync.on_finished("");
  ASSERT_TRUE(d.sync.finished(&why));
  EXPECT_EQ(why, "simulator finished");
}

TEST(Lockstep, ControllerStartWaitsForStateAndClock) {
  FakeController c;
  bool have_state = false;
  c.clock.at(0.3, [&] { c.sync.on_clock(0.0); });
  c.clock.at(0.7, [&] { have_state = true; c.sync.on_state(0.0); });
  EXPECT_TRUE(c.sync.await_simulator([&] { return have_state; }, nullptr));
  EXPECT_NEAR(c.clock.now(), 0.7, 0.01);
  // No simulator at all: false after lockstep_timeout, and the run is failed.
  FakeController d;
  EXPECT_FALSE(d.sync.await_simulator([] { return false; }, nullptr));
  EXPECT_NEAR(d.clock.now(), 30.0, 0.01);
  EXPECT_TRUE(d.sync.failed());
}

TEST(Lockstep, SimulatorWaitsForTheCommandOfItsStep) {
  FakeClock clock;
  SimulatorLockstep::Options o;
  SimulatorLockstep s(o, &clock);
  mppi::OdometryData od;
  s.publish_step(1.0, &od, &od);  // not attached: nothing on the wire
  clock.at(0.1, [&] { s.on_command(0.98, {1.0}); });       // the previous step's command, late
  clock.at(0.6, [&] { s.on_command(1.0, {5.0, 6.0}); });
  std::vector<double> cmd;
  EXPECT_EQ(s.await_answer(1.0, nullptr, &cmd), SimulatorLockstep::Answer::kCommand);
  EXPECT_DOUBLE_EQ(clock.now(), 0.6);
  EXPECT_EQ(cmd, (std::vector<double>{5.0, 6.0}));
  EXPECT_EQ(s.repeats(), 2u) << "the step went out again at 0.25 and 0.5 s";
  std::vector<double> latest;
  EXPECT_EQ(s.latest_command(&latest), 2u);
  EXPECT_EQ(latest, cmd);
}

TEST(Lockstep, SimulatorTakesTheAcknowledgementOfAStepWithoutCommand) {
  FakeClock clock;
  SimulatorLockstep s(SimulatorLockstep::Options{}, &clock);
  s.publish_step(2.0, nullptr, nullptr);
  clock.at(0.05, [&] { s.on_acknowledgement(1.98); });  // an older step's
  clock.at(0.1, [&] { s.on_acknowledgement(2.0); });
  std::vector<double> cmd{9.0};
  EXPECT_EQ(s.await_answer(2.0, nullptr, &cmd), SimulatorLockstep::Answer::kAcknowledged);
  EXPECT_DOUBLE_EQ(clock.now(), 0.1);
  EXPECT_EQ(cmd, std::vector<double>{9.0}) << "no command: nothing given back";
}

TEST(Lockstep, SimulatorTimesOutOrStops) {
  FakeClock clock;
  SimulatorLockstep::Options o;
  o.timeout = 1.0;
  SimulatorLockstep s(o, &clock);
  s.publish_step(0.0, nullptr, nullptr);
  EXPECT_EQ(s.await_answer(0.0, nullptr, nullptr), SimulatorLockstep::Answer::kTimeout);
  EXPECT_GT(clock.now(), 1.0);
  EXPECT_LT(clock.now(), 1.3);
  EXPECT_EQ(s.repeats(), 4u);
  std::atomic<bool> stop{false};
  clock.at(clock.now() + 0.1, [&] { stop.store(true); s.on_acknowledgement(-1.0); });
  EXPECT_EQ(s.await_answer(3.0, &stop, nullptr), SimulatorLockstep::Answer::kStopped);
}

// The two halves over loopback DDS, each on its own participant: commands on
// even steps, acknowledgements on odd ones, then the simulator's end of run.
TEST(Lockstep, ControllerAndSimulatorStepTogetherOverLoopback) {
  const int domain = 96;
  const int steps = 20;
  const double period = 0.02;
  std::string err;
  // The simulator's side.
  mppi::dds::NodeOptions so;
  so.domain_id = domain;
  so.node_name = "sim";
  auto sim_node = mppi::dds::Node::create(so, &err);
  ASSERT_TRUE(sim_node) << err;
  SimulatorLockstep sim(SimulatorLockstep::Options{});
  ASSERT_TRUE(sim.attach(*sim_node, &err)) << err;
  // The controller's side: the protocol half, an odometry reader and a command writer.
  mppi::dds::NodeOptions co;
  co.domain_id = domain;
  co.node_name = "ctl";
  auto ctl_node = mppi::dds::Node::create(co, &err);
  ASSERT_TRUE(ctl_node) << err;
  eprosima::fastdds::dds::DataWriter* cmd_w = nullptr;
  actuator_msgs::msg::dds_::Actuators_ last_cmd;
  std::mutex io_mu;
  ControllerLockstep* ctl_ptr = nullptr;
  ControllerLockstep ctl(timing(), nullptr, [&] {
    std::lock_guard<std::mutex> lk(io_mu);
    if (ctl_ptr->command_due(false) && cmd_w) cmd_w->write(&last_cmd);
    ctl_ptr->send_acknowledgement();
  });
  ctl_ptr = &ctl;
  ASSERT_TRUE(ctl.attach(*ctl_node, ControllerLockstep::Topics{}, true, &err)) << err;
  struct OdomIn : eprosima::fastdds::dds::DataReaderListener {
    ControllerLockstep* sync = nullptr;
    std::atomic<int> count{0};
    void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
      nav_msgs::msg::dds_::Odometry_ m;
      eprosima::fastdds::dds::SampleInfo info;
      while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        ++count;
        sync->on_state(mppi::dds::from_wire(m.header().stamp()).seconds());
      }
    }
  } odom_in;
  odom_in.sync = &ctl;
  ASSERT_TRUE(ctl_node->make_reader<nav_msgs::msg::dds_::Odometry_PubSubType>("odom", QosSpec{}, &odom_in, &err)) << err;
  cmd_w = ctl_node->make_writer<actuator_msgs::msg::dds_::Actuators_PubSubType>("command/motor_speed", QosSpec{}, &err);
  ASSERT_TRUE(cmd_w) << err;

  std::vector<SimulatorLockstep::Answer> answers;
  std::vector<std::vector<double>> commands;
  std::thread simulator([&] {
    if (!sim.await_controller(nullptr)) return;
    mppi::OdometryData od;
    for (int k = 0; k < steps; ++k) {
      od.position = {0.1 * k, 0, 1};
      sim.publish_step(k * period, &od, &od);
      std::vector<double> cmd;
      const auto a = sim.await_answer(k * period, nullptr, &cmd);
      answers.push_back(a);
      commands.push_back(cmd);
      if (a == SimulatorLockstep::Answer::kTimeout) return;
    }
    sim.finish("steps done");
  });
  ASSERT_TRUE(ctl.await_simulator([&] { return odom_in.count.load() > 0; }, cmd_w));
  int k = 0;
  for (; k < steps + 5; ++k) {
    const double t = ctl.now();
    EXPECT_NEAR(t, k * period, 1e-8);
    if (k % 2 == 0) {
      std::lock_guard<std::mutex> lk(io_mu);
      last_cmd.header().stamp().sec(mppi::Stamp::from_seconds(t).sec);
      last_cmd.header().stamp().nanosec(mppi::Stamp::from_seconds(t).nanosec);
      last_cmd.velocity() = {100.0 + k};
      cmd_w->write(&last_cmd);
      ctl.command_sent();
      ctl.command_due(true);
    }
    ctl.advance_to(t + period);
    if (ctl.finished(nullptr)) break;
  }
  simulator.join();
  std::string why;
  ASSERT_TRUE(ctl.finished(&why));
  EXPECT_EQ(why, "steps done");
  EXPECT_FALSE(ctl.failed());
  EXPECT_EQ(k, steps - 1) << "the controller ends with the simulator's last step";
  ASSERT_EQ(answers.size(), static_cast<std::size_t>(steps));
  for (int i = 0; i < steps; ++i) {
    if (i % 2 == 0) {
      EXPECT_EQ(answers[i], SimulatorLockstep::Answer::kCommand) << "step " << i;
      EXPECT_EQ(commands[i], std::vector<double>{100.0 + i}) << "step " << i;
    } else {
      EXPECT_EQ(answers[i], SimulatorLockstep::Answer::kAcknowledged) << "step " << i;
    }
  }
  EXPECT_GE(ctl.clock_count(), static_cast<std::uint64_t>(steps));
  ctl.detach();
  sim.detach();
}

// The dynamics' forward conversion undone: rotor speeds (the test model sends
// u as they are) and a wrench (force = u0..u2, torque x = u3).
TEST(Lockstep, CommandInversionUndoesTheDynamicsConversion) {
  PointDynamics dyn;
  std::vector<float> u(4);
  dyn.nominal_control(u.data());
  EXPECT_LT(mppi::dds::invert_command(dyn, false, {400, 410, 420, 430}, &u), 1e-6);
  EXPECT_NEAR(u[0], 400.f, 1e-2);
  EXPECT_NEAR(u[3], 430.f, 1e-2);
  EXPECT_LT(mppi::dds::invert_command(dyn, true, {7, 0, -1, 0.25, 0, 0}, &u), 1e-6);
  EXPECT_NEAR(u[0], 7.f, 1e-4);
  EXPECT_NEAR(u[2], -1.f, 1e-4);
  EXPECT_NEAR(u[3], 0.25f, 1e-4);
  // Out of the model's reach (a torque about y): the best point, a residual that says so.
  const double res = mppi::dds::invert_command(dyn, true, {7, 0, -1, 0.25, 1.0, 0}, &u);
  EXPECT_TRUE(std::isfinite(res));
  EXPECT_GT(res, 0.1);
  EXPECT_NEAR(u[0], 7.f, 1e-3);
  // The wrong number of rotor speeds cannot be inverted.
  EXPECT_TRUE(std::isinf(mppi::dds::invert_command(dyn, false, {1, 2, 3}, &u)));
}

// One participant per process and domain: nodes attach to it, it announces
// them all, and a request with other settings for that domain is refused.
TEST(DdsParticipant, SharedOnePerProcessAndDomain) {
  const int domain = 97;
  auto observer = make_peer(domain, "observer");  // a participant of its own
  ASSERT_TRUE(observer);
  Collector<rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_> info;
  QosSpec dq;
  dq.depth = 1;
  dq.transient_local = true;
  std::string err;
  ASSERT_TRUE(observer->make_reader_raw("ros_discovery_info",
                                        new rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_PubSubType(), dq, &info,
                                        &err))
      << err;

  mppi::dds::NodeOptions a;
  a.domain_id = domain;
  a.node_name = "goals";
  a.shared_participant = true;
  mppi::dds::NodeOptions b = a;
  b.node_name = "viz";
  b.node_namespace = "/uav1";
  auto goals = mppi::dds::Node::create(a, &err);
  ASSERT_TRUE(goals) << err;
  auto viz = mppi::dds::Node::create(b, &err);
  ASSERT_TRUE(viz) << err;
  EXPECT_EQ(goals->participant(), viz->participant());
  EXPECT_EQ(&goals->host(), &viz->host());
  EXPECT_EQ(goals->host().node_count(), 2);
  EXPECT_NE(goals->participant(), observer->participant());

  // Another setting for the same domain: one line, no second participant.
  mppi::dds::NodeOptions other = a;
  other.peers = {"127.0.0.1"};
  err.clear();
  EXPECT_FALSE(mppi::dds::Node::create(other, &err));
  EXPECT_NE(err.find("other network or security settings"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;

  // Readers and writers of both nodes; the data flows between them.
  Collector<rosgraph_msgs::msg::dds_::Clock_> got;
  auto* w = goals->make_writer<rosgraph_msgs::msg::dds_::Clock_PubSubType>("ping", QosSpec{}, &err);
  auto* r = viz->make_reader<rosgraph_msgs::msg::dds_::Clock_PubSubType>("/ping", QosSpec{}, &got, &err);
  ASSERT_TRUE(w && r) << err;
  ASSERT_TRUE(wait_until([&] {
    rosgraph_msgs::msg::dds_::Clock_ ck;
    ck.clock().sec(7);
    w->write(&ck);
    return got.count.load() > 0;
  }));
  EXPECT_EQ(got.get().clock().sec(), 7);

  // Both nodes on ros_discovery_info, with their own endpoints.
  ASSERT_TRUE(goals->announce(&err)) << err;
  ASSERT_TRUE(wait_until([&] { return info.count.load() > 0 && info.get().node_entities_info_seq().size() == 2; }))
      << info.count.load() << " samples";
  auto m = info.get();
  const mppi::dds::Gid gid = mppi::dds::Participant::gid_of(goals->participant()->guid());
  EXPECT_TRUE(std::equal(gid.begin(), gid.end(), m.gid().data().begin())) << "announced by the shared participant";
  EXPECT_EQ(m.node_entities_info_seq()[0].node_name(), "goals");
  EXPECT_EQ(m.node_entities_info_seq()[0].node_namespace(), "/");
  EXPECT_EQ(m.node_entities_info_seq()[0].writer_gid_seq().size(), 1u);
  EXPECT_EQ(m.node_entities_info_seq()[0].reader_gid_seq().size(), 0u);
  EXPECT_EQ(m.node_entities_info_seq()[1].node_name(), "viz");
  EXPECT_EQ(m.node_entities_info_seq()[1].node_namespace(), "/uav1");
  EXPECT_EQ(m.node_entities_info_seq()[1].reader_gid_seq().size(), 1u);

  // A node that goes takes its endpoints along and leaves the announcement.
  viz.reset();
  EXPECT_EQ(goals->host().node_count(), 1);
  ASSERT_TRUE(wait_until([&] { return info.get().node_entities_info_seq().size() == 1; }));
  EXPECT_EQ(info.get().node_entities_info_seq()[0].node_name(), "goals");

  // The participant goes with its last node; the next request makes a new one.
  goals.reset();
  auto again = mppi::dds::Node::create(other, &err);
  ASSERT_TRUE(again) << err;
  EXPECT_EQ(again->host().node_count(), 1);
  EXPECT_EQ(again->host().options().peers, std::vector<std::string>{"127.0.0.1"});
}
