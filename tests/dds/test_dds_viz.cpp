// Visualisation data and map clouds through the executive and the dds
// transport in lock-step (this test plays the simulator, as test_dds_failsafe):
// with controller.visualize_rollouts = N the MarkerArray on mppi/rollouts has
// the nominal line and N sampled rollouts of T+1 points each, the optimal path
// is published, and a map cloud applied by the transport (in latest_state(),
// not by a map source) reaches the optimizer as one map_changed() notification.
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <set>
#include <thread>

#include "actuator_msgs/msg/ActuatorsPubSubTypes.h"
#include "dds_test_util.hpp"
#include "mppi/config.hpp"
#include "mppi/executive.hpp"
#include "common/run_metrics.hpp"
#include "nav_msgs/msg/OdometryPubSubTypes.h"
#include "nav_msgs/msg/PathPubSubTypes.h"
#include "rosgraph_msgs/msg/ClockPubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"
#include "visualization_msgs/msg/MarkerArrayPubSubTypes.h"

using namespace mppi_test;
using mppi::dds::QosSpec;

namespace {

constexpr int kN = 5, kT = 20;

const char* kConfig = R"(
controller: {rollouts: 64, horizon: 20, dt: 0.02, rate: 50, threads: 1, state_timeout: 0.5, visualize_rollouts: 5}
dynamics: {plugin: quadrotor}
sampler: {plugin: gaussian, params: {sigma: [1.58, 0.07, 0.07, 0.07]}}
smoother: {plugin: none}
costs:
  - {name: goal, plugin: quadratic_goal, params: {q: [1, 1, 1, 0, 0, 0, 0.1, 0.1, 0.1, 0, 0, 0], reference_dims: 3}}
map: {plugin: empty, params: {size: [20, 20, 10], resolution: [1, 1, 1], origin: [-10, -10, 0]}}
transport:
  plugin: dds
  params: {domain_id: 93, lockstep: true, lockstep_state_grace: 0.05, lockstep_timeout: 20, wait_for_state: 10,
           map_topic: map, rollouts_rate: 1000, rollouts_max: 20}
mission: {start: [0, 0, 1], goals: [[1, 0, 1]], timeout: 100}
reference: {plugin: goal_sequence, params: {land: false}}
run: {duration: 2.0, plots: false, save_maps: false}
)";


}  // namespace

TEST(DdsViz, RolloutMarkersPathAndMapCloudNotification) {
  mppi::PipelineConfig cfg;
  try {
    cfg = mppi::parse_pipeline(kConfig, "viz.yaml");
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  LockstepPeer sim(93);
  ASSERT_TRUE(sim.ok()) << sim.error;
  auto& peer = sim.node;
  std::string err;
  auto* map_w = peer->make_writer<sensor_msgs::msg::dds_::PointCloud2_PubSubType>("map", QosSpec{}, &err);
  Collector<visualization_msgs::msg::dds_::MarkerArray_> markers;
  auto* mk_r = peer->make_reader<visualization_msgs::msg::dds_::MarkerArray_PubSubType>("mppi/rollouts", QosSpec{},
                                                                                        &markers, &err);
  Collector<nav_msgs::msg::dds_::Path_> path;
  auto* path_r = peer->make_reader<nav_msgs::msg::dds_::Path_PubSubType>("mppi/optimal_path", QosSpec{}, &path, &err);
  ASSERT_TRUE(map_w && mk_r && path_r) << err;

  mppi::ExecutiveOptions eo;
  eo.handle_signals = false;
  eo.quiet = true;
  auto exec = mppi::Executive::create(cfg, eo, &err);
  ASSERT_TRUE(exec) << err;
  mppi::RunResult result;
  std::thread runner([&] { result = exec->run(); });

  ASSERT_TRUE(wait_until([&] { return sim.matched() && matched_count(map_w) > 0; }));
  const double period = 0.02;
  const int steps = 100;  // 2.0 s: the run's duration, then one more tick ends it
  int answered = 0;
  for (int k = 0; k < steps; ++k) {
    if (k == 20) {
      auto pc = xyz_cloud({{3.5f, 2.5f, 1.5f}, {-4.5f, 0.5f, 2.5f}});  // two free cells of the controller's map
      map_w->write(&pc);
    }
    if (sim.step(10.0 + k * period)) ++answered;
  }
  sim.tick(10.0 + steps * period);
  runner.join();
  ASSERT_TRUE(result.ok) << result.error << " / " << result.stop_reason;
  EXPECT_EQ(answered, steps);

  // The rollout markers: nominal (id 0) and N sampled rollouts, T+1 points each.
  ASSERT_TRUE(wait_until([&] { return markers.count.load() > 0; }));
  const auto arr = markers.get();
  ASSERT_EQ(arr.markers().size(), static_cast<std::size_t>(kN + 1));
  for (std::size_t i = 0; i < arr.markers().size(); ++i) {
    const auto& mk = arr.markers()[i];
    EXPECT_EQ(mk.id(), static_cast<int>(i));
    EXPECT_EQ(mk.type(), 4) << "LINE_STRIP";
    ASSERT_EQ(mk.points().size(), static_cast<std::size_t>(kT + 1)) << "marker " << i;
    for (const auto& p : mk.points()) {
      EXPECT_TRUE(std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()));
      EXPECT_NEAR(p.z(), 1.0, 1.0) << "a rollout from hover stays near 1 m over 0.4 s";
    }
    // Every line starts at the state the controller received.
    EXPECT_NEAR(mk.points()[0].x(), 0.0, 1e-6);
    EXPECT_NEAR(mk.points()[0].z(), 1.0, 1e-6);
  }
  // The sampled rollouts are different samples (not copies of one line).
  int distinct = 0;
  for (int i = 2; i <= kN; ++i) {
    const auto& a = arr.markers()[i].points().back();
    const auto& b = arr.markers()[i - 1].points().back();
    if (a.x() != b.x() || a.y() != b.y() || a.z() != b.z()) ++distinct;
  }
  EXPECT_EQ(distinct, kN - 1);
  // The optimal path is published from the nominal states (T+1 poses).
  ASSERT_TRUE(wait_until([&] { return path.count.load() > 0; }));
  EXPECT_EQ(path.get().poses().size(), static_cast<std::size_t>(kT + 1));

  // The cloud changed the grid from inside the transport: one notification.
  EXPECT_EQ(metric(result, "dds_maps_received"), 1.0);
  EXPECT_EQ(metric(result, "map_notifications"), 1.0);
}
