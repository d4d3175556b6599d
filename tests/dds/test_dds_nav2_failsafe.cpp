// A transform that goes stale stops commanding: the executive with the dds
// transport (Nav2 interface: TF, TwistStamped on cmd_vel) in lock-step, this
// test playing the robot and Nav2 (clock, odometry in odom, map -> odom on
// /tf each step). map -> odom is withheld for 0.6 s of simulated time: the
// states are dropped (dds_dropped_tf), the failsafe engages once (zero
// velocity on cmd_vel) and releases when the transform is back.
#include <thread>

#include "common/run_metrics.hpp"
#include "dds_test_util.hpp"
#include "geometry_msgs/msg/TwistStampedPubSubTypes.h"
#include "mppi/config.hpp"
#include "mppi/executive.hpp"
#include "tf2_msgs/msg/TFMessagePubSubTypes.h"

using namespace mppi_test;

namespace {

const char* kConfig = R"(
controller: {rollouts: 64, horizon: 20, dt: 0.05, rate: 20, threads: 1, state_timeout: 0.2, failsafe: nominal}
dynamics: {plugin: diff_drive, params: {vx_max: 0.5, vx_min: -0.35, wz_max: 1.9}}
sampler: {plugin: gaussian, params: {sigma: [0.4, 0.9]}}
smoother: {plugin: none}
costs:
  - {name: goal, plugin: goal, params: {cost_weight: 5.0, threshold_to_consider: 100}}
transport:
  plugin: dds
  params: {domain_id: 85, lockstep: true, lockstep_state_grace: 0.5, lockstep_timeout: 20, wait_for_state: 10,
           command_type: twist_stamped, frame_id: odom, child_frame_id: base_link, goal_topic: "",
           tf: true, global_frame: map, transform_tolerance: 0.1}
mission: {start: [0, 0, 0], goals: [[3, 0, 0]], timeout: 100}
run: {duration: 7.0, plots: false, save_maps: false}
)";

/// TwistStamped commands by the step they answer (stamp to the ms): vx, wz.
struct TwistsByStep : eprosima::fastdds::dds::DataReaderListener {
  std::mutex mu;
  std::condition_variable cv;
  std::map<long, std::array<double, 2>> by_step;
  static long key(double t) { return std::lround(t * 1000); }
  void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
    geometry_msgs::msg::dds_::TwistStamped_ m;
    eprosima::fastdds::dds::SampleInfo info;
    while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard<std::mutex> lk(mu);
      by_step[key(mppi::dds::from_wire(m.header().stamp()).seconds())] = {m.twist().linear().x(),
                                                                          m.twist().angular().z()};
    }
    cv.notify_all();
  }
  bool wait_for(double t, double seconds = 10.0) {
    std::unique_lock<std::mutex> lk(mu);
    return cv.wait_for(lk, std::chrono::duration<double>(seconds), [&] { return by_step.count(key(t)) > 0; });
  }
  std::array<double, 2> at(double t) {
    std::lock_guard<std::mutex> lk(mu);
    const auto it = by_step.find(key(t));
    return it == by_step.end() ? std::array<double, 2>{NAN, NAN} : it->second;
  }
};

}  // namespace

TEST(DdsNav2Failsafe, StaleTransformStopsCommandingUntilItReturns) {
  mppi::PipelineConfig cfg;
  try {
    cfg = mppi::parse_pipeline(kConfig, "nav2_failsafe.yaml");
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  auto peer = make_peer(85, "nav2_robot");
  ASSERT_TRUE(peer);
  std::string err;
  const mppi::dds::QosSpec q;
  mppi::dds::QosSpec tfq;
  tfq.depth = 100;
  auto* odom = peer->make_writer<nav_msgs::msg::dds_::Odometry_PubSubType>("odom", q, &err);
  auto* clock = peer->make_writer<rosgraph_msgs::msg::dds_::Clock_PubSubType>("/clock", q, &err);
  auto* tf = peer->make_writer<tf2_msgs::msg::dds_::TFMessage_PubSubType>("/tf", tfq, &err);
  TwistsByStep cmds;
  auto* cmd = peer->make_reader<geometry_msgs::msg::dds_::TwistStamped_PubSubType>("cmd_vel", q, &cmds, &err);
  ASSERT_TRUE(odom && clock && tf && cmd) << err;

  mppi::ExecutiveOptions eo;
  eo.handle_signals = false;
  eo.quiet = true;
  auto exec = mppi::Executive::create(cfg, eo, &err);
  ASSERT_TRUE(exec) << err;
  mppi::RunResult result;
  std::thread runner([&] { result = exec->run(); });
  ASSERT_TRUE(wait_until([&] {
    return matched_count(odom) > 0 && matched_count(clock) > 0 && matched_count(tf) > 0 && matched_count(cmd) > 0;
  }));

  const double period = 0.05, t0 = 10.0;
  const int steps = 140, gap_begin = 40, gap_end = 52;  // no map -> odom for 0.6 s
  int answered = 0;
  auto publish_step = [&](int k, double t) {
    if (k < gap_begin || k >= gap_end) {
      geometry_msgs::msg::dds_::TransformStamped_ ts;
      mppi::dds::to_wire(mppi::Stamp::from_seconds(t), &ts.header().stamp());
      ts.header().frame_id("map");
      ts.child_frame_id("odom");
      ts.transform().translation().x(0.5);
      ts.transform().rotation().w(1.0);
      tf2_msgs::msg::dds_::TFMessage_ m;
      m.transforms().push_back(ts);
      tf->write(&m);
    }
    mppi::OdometryData od;
    od.stamp = mppi::Stamp::from_seconds(t);
    od.frame_id = "odom";
    od.child_frame_id = "base_link";
    nav_msgs::msg::dds_::Odometry_ om;
    mppi::dds::to_wire(od, &om);
    odom->write(&om);
    rosgraph_msgs::msg::dds_::Clock_ ck;
    mppi::dds::to_wire(od.stamp, &ck.clock());
    clock->write(&ck);
  };
  for (int k = 0; k < steps; ++k) {
    const double t = t0 + k * period;
    publish_step(k, t);
    bool got = cmds.wait_for(t, k == 0 ? 0.25 : 10.0);
    // The first step is repeated until answered, as a lock-step simulator repeats a step
    // (SimulatorLockstep::await_answer): our writers having matched the executive's readers does
    // not mean that its readers have matched them yet (discovery is not symmetric), and its first
    // odometry can overtake map -> odom on the other reader (dropped: no transform yet). Without
    // the repeat the executive would wait for a state that never comes and the step go unanswered.
    for (int r = 0; k == 0 && !got && r < 40; ++r) {
      publish_step(k, t);
      got = cmds.wait_for(t, 0.25);
    }
    if (got) ++answered;
  }
  rosgraph_msgs::msg::dds_::Clock_ ck;
  mppi::dds::to_wire(mppi::Stamp::from_seconds(t0 + steps * period), &ck.clock());
  clock->write(&ck);
  runner.join();
  // Odometry older than what this test sent, or a clock reset, came from another process on
  // domain 85 (this test run at the same time from another checkout on the same machine):
  // every later number is then that process's too.
  const double foreign = metric(result, "dds_dropped_out_of_order") + metric(result, "dds_clock_resets");
  ASSERT_EQ(foreign, 0.0) << "another process publishes odometry on domain 85; run this test alone on the machine";
  EXPECT_TRUE(result.ok) << result.error << " / " << result.stop_reason;
  EXPECT_EQ(answered, steps) << "every step got its command (zero velocity during the failsafe)";
  EXPECT_EQ(metric(result, "failsafe_engagements"), 1.0);
  // The transform is stale from 0.1 s into the gap; the state times out 0.2 s later.
  const double cycles = metric(result, "failsafe_cycles");
  EXPECT_GE(cycles, 4.0);
  EXPECT_LE(cycles, 12.0);
  // One state per step of the gap dropped, after the tolerance (0.1 s = 2 steps) ran out.
  // (Plus the first odometry when it overtook the first transform.)
  const double dropped = metric(result, "dds_dropped_tf");
  EXPECT_GE(dropped, gap_end - gap_begin - 3);
  EXPECT_LE(dropped, gap_end - gap_begin + 1);
  // Before: driving to the goal; in the failsafe: zero velocity; after: driving again.
  EXPECT_GT(cmds.at(t0 + 30 * period)[0], 0.05);
  const auto stop = cmds.at(t0 + 50 * period);
  EXPECT_EQ(stop[0], 0.0);
  EXPECT_EQ(stop[1], 0.0);
  EXPECT_GT(cmds.at(t0 + 70 * period)[0], 0.05);
}
