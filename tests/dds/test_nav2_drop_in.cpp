// mppi_run as a drop-in for Nav2's controller_server, two processes over
// loopback DDS (domain 167), with this test as what Nav2 does around it:
// mppi_sim --nav2 plays the robot, TF, the map server's costmap and the clock
// (lock-step); mppi_run (config/nav2_controller.yaml, copied, as a managed node
// with follow_path) is driven by this test as lifecycle manager and behaviour
// tree, with the official message types: configure -> activate, a FollowPath
// goal, a parameter changed through set_parameters while it executes, feedback
// and cmd_vel observed, the goal succeeds with the robot at the path's end;
// then deactivate -> cleanup, the YAML edited on disk, configure builds the
// new pipeline (the edited value, the file's weight again), activate, a second
// goal succeeds; shutdown ends mppi_run (exit 0). The final pose and the run's
// outcome come from mppi_sim's outputs. Lock-step: no assertion depends on the
// machine's speed (`timeout` is a safety net only).
#include <signal.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/summary_json.hpp"

#include "dds_test_util.hpp"
#include "geometry_msgs/msg/TwistStampedPubSubTypes.h"
#include "mppi/dds/ros2_follow_path.hpp"
#include "mppi/dds/ros2_lifecycle.hpp"
#include "mppi/dds/ros2_parameters.hpp"
#include "mppi/dds/service.hpp"

using namespace mppi_test;
using namespace mppi::dds;
namespace fs = std::filesystem;
namespace srv = rcl_interfaces::srv::dds_;
namespace nav2 = nav2_msgs::action::dds_;

namespace {

struct Events : eprosima::fastdds::dds::DataReaderListener {
  std::mutex mu;
  std::vector<std::array<int, 3>> seen;  // transition id, start state, goal state
  void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
    lc::TransitionEvent_ m;
    eprosima::fastdds::dds::SampleInfo info;
    while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard<std::mutex> lk(mu);
      seen.push_back({m.transition().id(), m.start_state().id(), m.goal_state().id()});
    }
  }
  int count(int id, int start, int goal) {
    std::lock_guard<std::mutex> lk(mu);
    int n = 0;
    for (const auto& e : seen) n += e[0] == id && e[1] == start && e[2] == goal;
    return n;
  }
};

/// Feedback of one goal (by the first byte of its id): the distances to go, in order.
struct Feedback : eprosima::fastdds::dds::DataReaderListener {
  std::mutex mu;
  std::map<int, std::vector<double>> distance;
  void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
    nav2::FollowPath_FeedbackMessage_ m;
    eprosima::fastdds::dds::SampleInfo info;
    while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard<std::mutex> lk(mu);
      distance[m.goal_id().uuid()[0]].push_back(m.feedback().distance_to_goal());
    }
  }
  std::vector<double> of(int id) {
    std::lock_guard<std::mutex> lk(mu);
    return distance[id];
  }
};

/// cmd_vel (TwistStamped): how many, and the largest forward speed.
struct CmdVel : eprosima::fastdds::dds::DataReaderListener {
  std::atomic<int> count{0};
  std::atomic<double> max_vx{0.0};
  void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
    geometry_msgs::msg::dds_::TwistStamped_ m;
    eprosima::fastdds::dds::SampleInfo info;
    while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      ++count;
      if (m.twist().linear().x() > max_vx.load()) max_vx.store(m.twist().linear().x());
    }
  }
};

nav2::FollowPath_SendGoal_Request_ make_goal(std::uint8_t id, std::array<double, 2> from, std::array<double, 2> to) {
  nav2::FollowPath_SendGoal_Request_ g;
  g.goal_id().uuid().fill(0);
  g.goal_id().uuid()[0] = id;
  g.goal().path().header().frame_id("odom");  // the controller's frame (map -> odom is the identity here)
  const int n = 1 + static_cast<int>(std::ceil(std::hypot(to[0] - from[0], to[1] - from[1]) / 0.05));
  for (int i = 0; i <= n; ++i) {
    geometry_msgs::msg::dds_::PoseStamped_ ps;
    ps.header().frame_id("odom");
    ps.pose().position().x(from[0] + (to[0] - from[0]) * i / n);
    ps.pose().position().y(from[1] + (to[1] - from[1]) * i / n);
    ps.pose().orientation().w(1.0);
    g.goal().path().poses().push_back(ps);
  }
  return g;
}

rcl::Parameter_ double_param(const std::string& name, double v) {
  rcl::Parameter_ p;
  p.name(name);
  p.value().type(kRosDouble);
  p.value().double_value(v);
  return p;
}

std::vector<std::string> last_csv_row(const fs::path& p, std::vector<std::string>* header) {
  std::ifstream f(p);
  std::string line, last, cell;
  if (std::getline(f, line))
    for (std::stringstream ss(line); std::getline(ss, cell, ',');) header->push_back(cell);
  while (std::getline(f, line))
    if (!line.empty()) last = line;
  std::vector<std::string> row;
  for (std::stringstream ss(last); std::getline(ss, cell, ',');) row.push_back(cell);
  return row;
}

}  // namespace

TEST(Nav2DropIn, LifecycleFollowPathParametersAndRebuildAgainstMppiSim) {
  const std::string src = MPPI_TEST_SOURCE_DIR, bin = MPPI_TEST_BINARY_DIR;
  const fs::path out = fs::path(bin) / "tests" / "nav2_drop_in";
  fs::remove_all(out);
  fs::create_directories(out);
  const int domain = 167;
  const fs::path yaml = out / "controller.yaml";
  std::string controller_yaml;
  {
    std::ifstream in(src + "/config/nav2_controller.yaml");
    std::stringstream ss;
    ss << in.rdbuf();
    controller_yaml = ss.str();
  }
  ASSERT_NE(controller_yaml.find("rollouts: 500"), std::string::npos);
  auto write_yaml = [&](const std::string& rollouts) {
    std::string t = controller_yaml;
    t.replace(t.find("rollouts: 500"), 13, "rollouts: " + rollouts);
    std::ofstream(yaml, std::ios::trunc) << t;
  };
  write_yaml("256");

  NodeOptions o;
  o.domain_id = domain;
  o.node_name = "lifecycle_manager_navigation";
  o.loopback_only = true;
  std::string err;
  auto node = Node::create(o, &err);
  ASSERT_TRUE(node) << err;
  Events events;
  Feedback feedback;
  CmdVel cmd_vel;
  ASSERT_TRUE(node->make_reader<lc::TransitionEvent_PubSubType>("/controller_server/transition_event",
                                                                services_qos(), &events, &err)) << err;
  ASSERT_TRUE(node->make_reader<nav2::FollowPath_FeedbackMessage_PubSubType>("follow_path/_action/feedback",
                                                                             services_qos(), &feedback, &err));
  ASSERT_TRUE(node->make_reader<geometry_msgs::msg::dds_::TwistStamped_PubSubType>("cmd_vel", QosSpec(), &cmd_vel,
                                                                                   &err));
  auto change = ServiceClient<lc_srv::ChangeState_Request_PubSubType, lc_srv::ChangeState_Response_PubSubType>::create(
      node.get(), "/controller_server/change_state", &err);
  auto get_state = ServiceClient<lc_srv::GetState_Request_PubSubType, lc_srv::GetState_Response_PubSubType>::create(
      node.get(), "/controller_server/get_state", &err);
  ASSERT_TRUE(change && get_state) << err;

  const std::string guard = "timeout -k 10 300 ";
  const fs::path sim_pid = out / "sim.pid";
  Child sim("sh -c 'echo $$ > " + sim_pid.string() + "; exec " + guard + bin + "/bin/mppi_sim " + src +
            "/config/nav2_sim.yaml --nav2 --nav2-map " + src + "/config/maps/nav2_room.yaml --map-odom 0 0 0 " +
            "--quiet --domain " + std::to_string(domain) + " --output " + (out / "sim").string() +
            " --lockstep-timeout 120 --set mission.timeout=100000'");
  const std::string d = std::to_string(domain);
  Child ctl(guard + bin + "/bin/mppi_run " + yaml.string() + " --quiet --no-plots --output " +
            (out / "ctl").string() + " --set transport.params.domain_id=" + d + " --set map.params.domain_id=" + d +
            " --set transport.params.lifecycle=true --set transport.params.follow_path=true" +
            " --set transport.params.inactive_command=nominal" +  // zero velocity without a goal, as Nav2
            " --set transport.params.service_timeout=30" +        // parameters wait for a lock-step cycle
            " --set 'transport.params.path_topic=\"\"' --set mission.timeout=100000");
  ASSERT_TRUE(sim.started() && ctl.started());
  // A failed assertion must not leave the children waiting (their destructors wait for them).
  bool finished = false;
  auto stop_sim = [&] {
    std::ifstream pf(sim_pid);
    int pid = 0;
    pf >> pid;
    if (pid > 0) ::kill(pid, SIGINT);
    return pid;
  };
  struct AtExit {
    std::function<void()> f;
    ~AtExit() { f(); }
  } at_exit{[&] {
    if (finished) return;
    for (std::uint8_t t : {kTransitionActiveShutdown, kTransitionInactiveShutdown, kTransitionUnconfiguredShutdown}) {
      lc_srv::ChangeState_Request_ rq;
      rq.transition().id(t);
      lc_srv::ChangeState_Response_ r;
      change->call(rq, &r, 5);
    }
    stop_sim();
  }};

  ASSERT_TRUE(change->wait_for_service(30) && get_state->wait_for_service(10)) << ctl.output();
  auto state = [&] {
    lc_srv::GetState_Response_ r;
    EXPECT_TRUE(get_state->call_retry(lc_srv::GetState_Request_(), &r, 10, 1.0));
    return r.current_state().id();
  };
  auto transition = [&](std::uint8_t id) {
    lc_srv::ChangeState_Request_ rq;
    rq.transition().id(id);
    lc_srv::ChangeState_Response_ r;
    EXPECT_TRUE(change->call_retry(rq, &r, 3, 60.0)) << static_cast<int>(id);  // configure waits for the costmap
    return r.success();
  };
  auto get_value = [&](const std::string& name) {
    auto get = ServiceClient<srv::GetParameters_Request_PubSubType, srv::GetParameters_Response_PubSubType>::create(
        node.get(), "/controller_server/get_parameters", &err, parameters_qos());
    EXPECT_TRUE(get && get->wait_for_service(20));
    srv::GetParameters_Request_ rq;
    rq.names({name});
    srv::GetParameters_Response_ r;
    // Read between two control cycles: in lock-step a cycle waits for the simulator's step.
    EXPECT_TRUE(get->call_retry(rq, &r, 3, 40.0)) << name;
    return r.values().empty() ? rcl::ParameterValue_() : r.values()[0];
  };
  // One goal: sent, its feedback, its result (each pipeline has its own action server).
  auto follow = [&](std::uint8_t id, std::array<double, 2> from, std::array<double, 2> to,
                    const std::function<void()>& while_executing) {
    auto send = ServiceClient<nav2::FollowPath_SendGoal_Request_PubSubType,
                              nav2::FollowPath_SendGoal_Response_PubSubType>::create(
        node.get(), "follow_path/_action/send_goal", &err);
    auto result = ServiceClient<nav2::FollowPath_GetResult_Request_PubSubType,
                                nav2::FollowPath_GetResult_Response_PubSubType>::create(
        node.get(), "follow_path/_action/get_result", &err);
    EXPECT_TRUE(send && result && send->wait_for_service(20) && result->wait_for_service(20));
    nav2::FollowPath_SendGoal_Response_ sr;
    EXPECT_TRUE(send->call_retry(make_goal(id, from, to), &sr, 10, 2.0));
    EXPECT_TRUE(sr.accepted());
    while_executing();
    nav2::FollowPath_GetResult_Request_ rq;
    rq.goal_id().uuid().fill(0);
    rq.goal_id().uuid()[0] = id;
    nav2::FollowPath_GetResult_Response_ r;
    EXPECT_TRUE(result->call_retry(rq, &r, 3, 120.0));  // answered when the goal ends
    return r;
  };

  // ---- the lifecycle manager brings the controller up
  EXPECT_EQ(state(), kStateUnconfigured);
  ASSERT_TRUE(transition(kTransitionConfigure)) << ctl.output();
  EXPECT_EQ(state(), kStateInactive);
  EXPECT_EQ(get_value("controller.rollouts").integer_value(), 256);
  ASSERT_TRUE(transition(kTransitionActivate)) << ctl.output();
  EXPECT_EQ(state(), kStateActive);

  // ---- goal 1, with a parameter changed while it executes
  const int cmd_before = cmd_vel.count.load();
  // Feedback goes out every 0.1 s of wall time while the robot moves in lock-step time: how many
  // messages a goal gets depends on the machine; the first one comes while goal 1 executes (1.6 m).
  auto r1 = follow(1, {1.0, 2.0}, {2.6, 2.0}, [&] {
    EXPECT_TRUE(wait_until([&] { return !feedback.of(1).empty(); }, 60)) << "feedback of goal 1";
    auto set = ServiceClient<srv::SetParameters_Request_PubSubType, srv::SetParameters_Response_PubSubType>::create(
        node.get(), "/controller_server/set_parameters", &err, parameters_qos());
    ASSERT_TRUE(set && set->wait_for_service(20));
    srv::SetParameters_Request_ sq;
    sq.parameters({double_param("costs.path_follow.cost_weight", 8.0)});
    srv::SetParameters_Response_ sr;
    ASSERT_TRUE(set->call_retry(sq, &sr, 3, 40.0));
    ASSERT_EQ(sr.results().size(), 1u);
    EXPECT_TRUE(sr.results()[0].successful()) << sr.results()[0].reason();
    EXPECT_EQ(get_value("costs.path_follow.cost_weight").double_value(), 8.0);
  });
  EXPECT_EQ(r1.status(), kGoalSucceeded) << r1.result().error_msg() << "\n" << ctl.output();
  EXPECT_EQ(r1.result().error_code(), kFollowPathNone);
  const auto fb1 = feedback.of(1);
  ASSERT_FALSE(fb1.empty());
  for (double d : fb1) {
    EXPECT_GE(d, 0.0);
    EXPECT_LE(d, 1.6 + 0.05) << "the straight-line distance from the robot to the path's end";
  }
  EXPECT_LE(fb1.back(), fb1.front()) << "the distance to go does not grow";
  EXPECT_GT(cmd_vel.count.load(), cmd_before + 10) << "cmd_vel while the goal executed";
  EXPECT_GT(cmd_vel.max_vx.load(), 0.2) << "the robot was driven forward";

  // ---- down, the YAML edited, up again: the new pipeline
  ASSERT_TRUE(transition(kTransitionDeactivate));
  EXPECT_EQ(state(), kStateInactive);
  ASSERT_TRUE(transition(kTransitionCleanup));
  EXPECT_EQ(state(), kStateUnconfigured);
  write_yaml("192");
  ASSERT_TRUE(transition(kTransitionConfigure)) << ctl.output();
  EXPECT_EQ(get_value("controller.rollouts").integer_value(), 192) << "configure read the edited file";
  EXPECT_EQ(get_value("costs.path_follow.cost_weight").double_value(), 5.0) << "the file's value, not the one set";
  ASSERT_TRUE(transition(kTransitionActivate)) << ctl.output();
  EXPECT_EQ(state(), kStateActive);
  auto r2 = follow(2, {2.6, 2.0}, {3.1, 2.0}, [] {});
  EXPECT_EQ(r2.status(), kGoalSucceeded) << r2.result().error_msg() << "\n" << ctl.output();

  // Each transition published its two events (configure and activate twice).
  EXPECT_EQ(events.count(kTransitionConfigure, kStateUnconfigured, kStateConfiguring), 2);
  EXPECT_EQ(events.count(10, kStateConfiguring, kStateInactive), 2);
  EXPECT_EQ(events.count(30, kStateActivating, kStateActive), 2);
  EXPECT_EQ(events.count(20, kStateCleaningUp, kStateUnconfigured), 1);

  ASSERT_TRUE(transition(kTransitionActiveShutdown));
  EXPECT_EQ(ctl.wait(), 0) << ctl.output();
  // The simulator is stopped as a user stops it (SIGINT): it writes its outputs.
  ASSERT_GT(stop_sim(), 0);
  sim.wait();
  finished = true;
  const auto c = read_json(out / "ctl" / "summary.json");
  const auto s = read_json(out / "sim" / "summary.json");
  ASSERT_FALSE(c.is_null()) << ctl.output();
  ASSERT_FALSE(s.is_null()) << sim.output();
  EXPECT_EQ(c.value("stop_reason", std::string()), "lifecycle shutdown");
  EXPECT_EQ(c["config"]["controller"].value("rollouts", 0), 192);
  EXPECT_EQ(num(c, "follow_path_goals_succeeded"), 1.0) << "the second pipeline's goal";
  EXPECT_EQ(num(c, "failsafe_engagements"), 0.0);
  EXPECT_EQ(num(s, "n_collisions"), 0.0) << s.dump(1);
  EXPECT_EQ(num(s, "sim_commands_rejected"), 0.0);
  // The robot stands at the second path's end (goal tolerance 0.25 m).
  std::vector<std::string> header;
  const auto last = last_csv_row(out / "sim" / "trajectory.csv", &header);
  int tx = -1, ty = -1;
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "true_x") tx = static_cast<int>(i);
    if (header[i] == "true_y") ty = static_cast<int>(i);
  }
  ASSERT_TRUE(tx >= 0 && ty >= 0 && static_cast<int>(last.size()) > std::max(tx, ty));
  const double fx = std::atof(last[tx].c_str()), fy = std::atof(last[ty].c_str());
  EXPECT_LT(std::hypot(fx - 3.1, fy - 2.0), 0.3) << fx << ", " << fy;
  std::printf("nav2 drop-in: final pose (%.3f, %.3f), %zu + %zu feedback messages, %d cmd_vel\n", fx, fy,
              fb1.size(), feedback.of(2).size(), cmd_vel.count.load());
}
