// Goals from the wire through the executive and the dds transport in
// lock-step (this test plays the simulator, as test_dds_failsafe): the
// transport checks the wire only (finite, frame), the executive refuses a goal
// outside the controller's map (event, `rejected_goals`) and hands one inside
// it to the reference provider.
#include <thread>

#include "common/run_metrics.hpp"
#include "dds_test_util.hpp"
#include "geometry_msgs/msg/PoseStampedPubSubTypes.h"
#include "mppi/config.hpp"
#include "mppi/executive.hpp"

using namespace mppi_test;
using mppi::dds::QosSpec;

namespace {

// The controller's map: 20 x 20 x 10 m from (-10, -10, 0).
const char* kConfig = R"(
controller: {rollouts: 64, horizon: 20, dt: 0.02, rate: 50, threads: 1, state_timeout: 0.5}
dynamics: {plugin: quadrotor}
sampler: {plugin: gaussian, params: {sigma: [1.58, 0.07, 0.07, 0.07]}}
smoother: {plugin: none}
costs:
  - {name: goal, plugin: quadratic_goal, params: {q: [1, 1, 1, 0, 0, 0, 0.1, 0.1, 0.1, 0, 0, 0], reference_dims: 3}}
map: {plugin: empty, params: {size: [20, 20, 10], resolution: [1, 1, 1], origin: [-10, -10, 0]}}
transport:
  plugin: dds
  params: {domain_id: 94, lockstep: true, lockstep_state_grace: 0.05, lockstep_timeout: 20, wait_for_state: 10}
mission: {start: [0, 0, 1], goals: [[1, 0, 1]], timeout: 100}
reference: {plugin: goal_sequence, params: {land: false}}
run: {duration: 2.0, plots: false, save_maps: false}
)";

geometry_msgs::msg::dds_::PoseStamped_ goal(double x, double y, double z) {
  geometry_msgs::msg::dds_::PoseStamped_ ps;
  ps.header().frame_id("world");
  ps.pose().position().x(x);
  ps.pose().position().y(y);
  ps.pose().position().z(z);
  ps.pose().orientation().w(1.0);
  return ps;
}

}  // namespace

TEST(DdsGoals, OutsideTheMapRefusedByTheExecutiveInsideAccepted) {
  mppi::PipelineConfig cfg;
  try {
    cfg = mppi::parse_pipeline(kConfig, "goals.yaml");
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  LockstepPeer sim(94);
  ASSERT_TRUE(sim.ok()) << sim.error;
  std::string err;
  auto* goal_w = sim.node->make_writer<geometry_msgs::msg::dds_::PoseStamped_PubSubType>("goal_pose", QosSpec{}, &err);
  ASSERT_TRUE(goal_w) << err;

  CaptureLogger log;
  mppi::ExecutiveOptions eo;
  eo.handle_signals = false;
  eo.quiet = true;
  eo.logger = &log;
  auto exec = mppi::Executive::create(cfg, eo, &err);
  ASSERT_TRUE(exec) << err;
  mppi::RunResult result;
  std::thread runner([&] { result = exec->run(); });

  ASSERT_TRUE(wait_until([&] { return sim.matched() && matched_count(goal_w) > 0; }));
  const double period = 0.02;
  const int steps = 100;  // 2.0 s: the run's duration, then one more tick ends it
  bool refused_seen = false;
  int answered = 0;
  for (int k = 0; k < steps; ++k) {
    if (k == 10) {
      auto g = goal(50.0, 1.0, 1.0);  // outside the map
      goal_w->write(&g);
    }
    // The second goal once the executive has refused the first (both would
    // otherwise meet in the transport, which hands over the newest only). The
    // executive waits for the next step meanwhile (lock-step); its recorder
    // thread writes the event.
    if (k == 50) {
      refused_seen = wait_until([&] { return log.contains("is outside the map: refused"); });
      auto g = goal(4.0, 1.0, 1.0);
      goal_w->write(&g);
    }
    if (sim.step(10.0 + k * period)) ++answered;
  }
  sim.tick(10.0 + steps * period);
  runner.join();
  ASSERT_TRUE(result.ok) << result.error << " / " << result.stop_reason;
  EXPECT_EQ(answered, steps);
  EXPECT_TRUE(refused_seen) << "the executive did not refuse the goal outside the map";
  EXPECT_EQ(metric(result, "dds_goals_received"), 2.0);
  EXPECT_EQ(metric(result, "dds_goals_refused"), 0.0) << "the transport checks the wire only";
  EXPECT_EQ(metric(result, "rejected_goals"), 1.0);
  EXPECT_TRUE(wait_until([&] { return log.contains("new goal (4.00, 1.00, 1.00) from the transport"); }));
}
