// mppi_sim as the Nav2 environment and mppi_run in Nav2's controller_server
// place, two processes over loopback DDS (config/nav2_sim.yaml,
// config/nav2_controller.yaml): mppi_sim publishes TF (map -> odom ->
// base_link, odom offset from map so that a controller ignoring TF would be
// 0.5 m off), the odometry in odom, the costmap of maps/nav2_room.yaml and an
// A* path on `plan`; the controller takes the costmap through the
// nav2_costmap map source, the pose through TF, the path through its path
// input and drives with TwistStamped on cmd_vel, in lock-step (no assertion
// depends on the machine's speed; `timeout` is a safety net only). Asserted:
// the goal is reached without a collision, around the block that stands on the
// straight line (the costmap was used), the controller's poses are the
// simulator's in map (TF was applied), nothing was dropped or refused (this test
// reads the controller's optimal_trajectory).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/summary_json.hpp"

#include "dds_test_util.hpp"
#include "nav_msgs/msg/PathPubSubTypes.h"

using namespace mppi_test;
namespace fs = std::filesystem;

namespace {
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  int col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
};
Csv read_csv(const fs::path& p) {
  Csv c;
  std::ifstream f(p);
  std::string line, cell;
  if (!std::getline(f, line)) return c;
  for (std::stringstream ss(line); std::getline(ss, cell, ',');) c.header.push_back(cell);
  while (std::getline(f, line)) {
    std::vector<double> r;
    for (std::stringstream ss(line); std::getline(ss, cell, ',');) r.push_back(std::atof(cell.c_str()));
    c.rows.push_back(r);
  }
  return c;
}
/// The first pose (the state the iteration started from) of each optimal
/// trajectory the controller publishes, by stamp.
struct FirstPoses : eprosima::fastdds::dds::DataReaderListener {
  std::mutex mu;
  std::vector<std::array<double, 3>> seen;  // t, x, y
  std::string frame;
  void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
    nav_msgs::msg::dds_::Path_ m;
    eprosima::fastdds::dds::SampleInfo info;
    while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data || m.poses().empty()) continue;
      std::lock_guard<std::mutex> lk(mu);
      frame = m.header().frame_id();
      seen.push_back({mppi::dds::from_wire(m.header().stamp()).seconds(), m.poses()[0].pose().position().x(),
                      m.poses()[0].pose().position().y()});
    }
  }
};
}  // namespace

TEST(Nav2TwoProcess, RobotDrivesThePlanAroundTheBlockToTheGoal) {
  const std::string src = MPPI_TEST_SOURCE_DIR, bin = MPPI_TEST_BINARY_DIR;
  const fs::path out = fs::path(bin) / "tests" / "nav2_two_process";
  fs::remove_all(out);
  const std::string domain = "84";
  const std::string guard = "timeout -k 10 300 ";
  // This test watches the controller's optimal trajectory (Nav2 MPPI's optimal_trajectory).
  auto watch = make_peer(std::stoi(domain), "watch");
  ASSERT_TRUE(watch);
  FirstPoses first;
  std::string err;
  ASSERT_TRUE(watch->make_reader<nav_msgs::msg::dds_::Path_PubSubType>("optimal_trajectory", mppi::dds::QosSpec{},
                                                                      &first, &err))
      << err;
  Child sim(guard + bin + "/bin/mppi_sim " + src + "/config/nav2_sim.yaml --nav2 --nav2-map " + src +
            "/config/maps/nav2_room.yaml --map-odom 0.5 -0.25 0.1 --quiet --domain " + domain + " --output " +
            (out / "sim").string() + " --lockstep-timeout 60");
  Child ctl(guard + bin + "/bin/mppi_run " + src + "/config/nav2_controller.yaml --quiet --no-plots --output " +
            (out / "ctl").string() + " --set transport.params.domain_id=" + domain +
            " --set map.params.domain_id=" + domain +
            " --set transport.params.path_rate=0");  // optimal_trajectory every iteration, not at 10 Hz wall time
  ASSERT_TRUE(sim.started() && ctl.started());
  const int sim_rc = sim.wait();
  const int ctl_rc = ctl.wait();
  EXPECT_EQ(sim_rc, 0) << "mppi_sim:\n" << sim.output();
  EXPECT_EQ(ctl_rc, 0) << "mppi_run:\n" << ctl.output();
  const auto s = read_json(out / "sim" / "summary.json");
  const auto c = read_json(out / "ctl" / "summary.json");
  ASSERT_FALSE(s.is_null()) << sim.output();
  ASSERT_FALSE(c.is_null()) << ctl.output();

  // The goal, without a collision, every step commanded.
  EXPECT_EQ(s.value("stop_reason", std::string()), "ground_sim: mission complete") << s.dump(1);
  EXPECT_EQ(num(s, "goals_reached"), 1.0) << s.dump(1);
  EXPECT_EQ(num(s, "n_collisions"), 0.0) << s.dump(1);
  const double steps = num(s, "sim_steps");
  EXPECT_GT(steps, 100.0);
  EXPECT_EQ(num(s, "sim_commands_applied"), steps);
  EXPECT_EQ(num(s, "sim_commands_rejected"), 0.0);
  EXPECT_EQ(num(s, "sim_lockstep_timeouts"), 0.0);

  // The controller: one path, the costmap, every pose resolved through TF, no failsafe.
  EXPECT_EQ(num(c, "nav2_paths_received"), 1.0) << c.dump(1);
  EXPECT_EQ(num(c, "nav2_paths_refused"), 0.0);
  EXPECT_GE(num(c, "costmap_accepted"), 1.0);
  EXPECT_EQ(num(c, "costmap_refused"), 0.0);
  EXPECT_GT(num(c, "nav2_tf_received"), steps - 1);
  EXPECT_EQ(num(c, "nav2_tf_refused"), 0.0);
  // The very first odometry may overtake the latched map -> odom (another reader): it is dropped
  // and the step's repeat taken (dds_odom_accepted below); no later state lacks its transform.
  EXPECT_LE(num(c, "dds_dropped_tf"), 1.0);
  EXPECT_EQ(num(c, "dds_odom_accepted"), steps);
  EXPECT_EQ(num(c, "failsafe_engagements"), 0.0);

  // Around the block (x 3.6..4.4, y 1.2..2.6; robot radius 0.2): the costmap was used.
  const Csv st = read_csv(out / "sim" / "trajectory.csv");
  ASSERT_GT(st.rows.size(), 100u);
  const int tx = st.col("true_x"), ty = st.col("true_y"), tt = st.col("t");
  double off_line = 0.0;
  for (const auto& r : st.rows)
    if (r[tx] > 3.5 && r[tx] < 4.5) off_line = std::max(off_line, std::fabs(r[ty] - 2.0));
  EXPECT_GT(off_line, 0.75) << "the robot did not go around the block";
  EXPECT_LT(std::hypot(st.rows.back()[tx] - 7.0, st.rows.back()[ty] - 2.0), 0.3);
  // The controller's state is the simulator's pose in map (estimator: truth), not the odom-frame
  // numbers on the wire (0.5 m and 0.1 rad away): the TF chain was applied.
  double worst = 0.0;
  std::size_t compared = 0;
  {
    std::lock_guard<std::mutex> lk(first.mu);
    EXPECT_EQ(first.frame, "map");
    // The stamp is the controller's clock when the I/O thread published, which may already be
    // the next step's: the nearest of the steps within one period.
    for (const auto& p : first.seen) {
      double best = 1e9;
      for (const auto& r : st.rows)
        if (std::fabs(r[tt] - p[0]) < 0.05 + 1e-6) best = std::min(best, std::hypot(p[1] - r[tx], p[2] - r[ty]));
      if (best > 1e8) continue;
      worst = std::max(worst, best);
      ++compared;
    }
  }
  EXPECT_GT(compared, 10u);
  EXPECT_LT(worst, 1e-3) << "controller poses differ from the simulator's by " << worst << " m";
  std::printf("nav2 two-process: %.0f steps, %.2f s simulated, detour %.2f m off the line, pose difference %.2g m\n",
              steps, num(s, "time_s"), off_line, worst);
}
