// mppi_run as a ROS 2 managed node, this test as the other side (a
// lifecycle manager and `ros2 param`, built from the official definitions
// with the service layer), two processes over Fast DDS on loopback (domain
// 145). The node starts unconfigured (no pipeline) and publishes no command;
// configure builds the pipeline (its parameter services come up), activate
// starts the commands (the failsafe's nominal input: no odometry
// comes) and the bond heartbeat; parameters are read and set while the loop
// runs (a good set takes effect, bad ones are refused with a reason and
// change nothing); deactivate stops the bond; shutdown ends the run, whose
// summary.json carries the node's counters. Then follow_path (domain 147),
// and follow_path with TF and Nav2's speed limit (domain 161).
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "bond/msg/StatusPubSubTypes.h"
#include "dds_test_util.hpp"
#include "geometry_msgs/msg/TwistPubSubTypes.h"
#include "mppi/dds/ros2_follow_path.hpp"
#include "mppi/dds/ros2_lifecycle.hpp"
#include "mppi/dds/ros2_parameters.hpp"
#include "mppi/dds/service.hpp"
#include "nav2_msgs/msg/SpeedLimitPubSubTypes.h"
#include "nav_msgs/msg/PathPubSubTypes.h"
#include "tf2_msgs/msg/TFMessagePubSubTypes.h"

using namespace mppi_test;
using namespace mppi::dds;
namespace fs = std::filesystem;
namespace srv = rcl_interfaces::srv::dds_;

namespace {

const char* kConfig = R"(
controller: {rollouts: 32, horizon: 10, dt: 0.05, rate: 20, threads: 1, seed: 1}
dynamics: {plugin: diff_drive}
sampler: {plugin: gaussian, params: {sigma: [0.2, 0.2]}}
smoother: {plugin: none}
costs:
  - {name: goal, plugin: goal, params: {cost_weight: 5.0, threshold_to_consider: 1000.0}}
transport:
  plugin: dds
  params: {domain_id: 145, node_name: controller_server, lifecycle: true, wait_for_state: 0,
           bond_heartbeat_period: 0.05, path_rate: 0, rollouts_rate: 0, diagnostics_rate: 0}
mission: {start: [0, 0, 0], goals: [[3, 0, 0]], timeout: 1000}
reference: {plugin: goal_sequence, params: {yaw_mode: goal, land: false}}
run: {duration: 60, plots: false, save_maps: false}
)";

rcl::Parameter_ double_param(const std::string& name, double v) {
  rcl::Parameter_ p;
  p.name(name);
  p.value().type(kRosDouble);
  p.value().double_value(v);
  return p;
}

// A robot standing at the origin of `frame`: odometry at 50 Hz on its own
// thread, stopped and joined when the object goes.
class StandingRobot {
 public:
  StandingRobot(eprosima::fastdds::dds::DataWriter* odom, std::string frame)
      : odom_(odom), frame_(std::move(frame)), thread_([this] { run(); }) {}
  ~StandingRobot() {
    publishing_.store(false);
    thread_.join();
  }

 private:
  void run() {
    while (publishing_.load()) {
      nav_msgs::msg::dds_::Odometry_ m;
      to_wire(mppi::Stamp::from_seconds(std::chrono::duration<double>(
                                            std::chrono::system_clock::now().time_since_epoch()).count()),
              &m.header().stamp());
      m.header().frame_id(frame_);
      m.child_frame_id("base_link");
      m.pose().pose().orientation().w(1.0);
      odom_->write(&m);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  eprosima::fastdds::dds::DataWriter* odom_;
  std::string frame_;
  std::atomic<bool> publishing_{true};
  std::thread thread_;
};

}  // namespace

TEST(Ros2Node, MppiRunServesLifecycleAndParametersOverDds) {
  const std::string bin = MPPI_TEST_BINARY_DIR;
  const fs::path out = fs::path(bin) / "tests" / "ros2_node";
  fs::remove_all(out);
  fs::create_directories(out);
  { std::ofstream(out / "node.yaml") << kConfig; }

  NodeOptions o;
  o.domain_id = 145;
  o.node_name = "lifecycle_manager";
  o.loopback_only = true;
  std::string err;
  auto node = Node::create(o, &err);
  ASSERT_TRUE(node) << err;
  Collector<actuator_msgs::msg::dds_::Actuators_> commands;
  Collector<bond::msg::dds_::Status_> bonds;
  auto* command_reader = node->make_reader<actuator_msgs::msg::dds_::Actuators_PubSubType>(
      "command/motor_speed", QosSpec(), &commands, &err);
  ASSERT_TRUE(command_reader) << err;
  QosSpec bq;
  bq.depth = 100;
  ASSERT_TRUE(node->make_reader<bond::msg::dds_::Status_PubSubType>("bond", bq, &bonds, &err)) << err;
  auto change = ServiceClient<lc_srv::ChangeState_Request_PubSubType, lc_srv::ChangeState_Response_PubSubType>::create(
      node.get(), "/controller_server/change_state", &err);
  auto get_state = ServiceClient<lc_srv::GetState_Request_PubSubType, lc_srv::GetState_Response_PubSubType>::create(
      node.get(), "/controller_server/get_state", &err);
  auto get = ServiceClient<srv::GetParameters_Request_PubSubType, srv::GetParameters_Response_PubSubType>::create(
      node.get(), "/controller_server/get_parameters", &err, parameters_qos());
  auto set = ServiceClient<srv::SetParameters_Request_PubSubType, srv::SetParameters_Response_PubSubType>::create(
      node.get(), "/controller_server/set_parameters", &err, parameters_qos());
  ASSERT_TRUE(change && get_state && get && set) << err;

  // Safety net only (a hung child must not hang ctest); the run ends on shutdown.
  Child run("timeout -k 5 90 " + bin + "/bin/mppi_run " + (out / "node.yaml").string() + " --output " +
            (out / "run").string() + " --quiet --no-plots");
  ASSERT_TRUE(run.started());
  ASSERT_TRUE(get_state->wait_for_service(30)) << run.output();
  ASSERT_TRUE(change->wait_for_service(10));

  // The first call of each client may be repeated (see ServiceClient::call_retry).
  lc_srv::GetState_Response_ first_state;
  ASSERT_TRUE(get_state->call_retry(lc_srv::GetState_Request_(), &first_state, 10, 1.0)) << run.output();
  EXPECT_EQ(first_state.current_state().id(), kStateUnconfigured);
  lc_srv::ChangeState_Request_ early;
  early.transition().id(kTransitionActivate);
  lc_srv::ChangeState_Response_ refused;
  ASSERT_TRUE(change->call_retry(early, &refused, 10, 1.0));
  EXPECT_FALSE(refused.success()) << "activate before configure is refused";

  auto state = [&] {
    lc_srv::GetState_Response_ r;
    EXPECT_TRUE(get_state->call(lc_srv::GetState_Request_(), &r, 10));
    return r.current_state().id();
  };
  auto transition = [&](std::uint8_t id) {
    lc_srv::ChangeState_Request_ rq;
    rq.transition().id(id);
    lc_srv::ChangeState_Response_ r;
    EXPECT_TRUE(change->call(rq, &r, 60)) << int(id) << "\n" << run.output();  // configure builds the pipeline
    return r.success();
  };
  auto get_value = [&](const std::string& name) {
    srv::GetParameters_Request_ rq;
    rq.names({name});
    srv::GetParameters_Response_ r;
    EXPECT_TRUE(get->call(rq, &r, 10));
    EXPECT_EQ(r.values().size(), 1u);
    return r.values().empty() ? rcl::ParameterValue_() : r.values()[0];
  };

  EXPECT_EQ(state(), kStateUnconfigured);
  EXPECT_TRUE(transition(kTransitionConfigure));
  EXPECT_EQ(state(), kStateInactive);
  // configure built the pipeline: its parameter services are up (the first call may be repeated).
  ASSERT_TRUE(get->wait_for_service(10) && set->wait_for_service(10));
  srv::SetParameters_Response_ no_set;
  ASSERT_TRUE(set->call_retry(srv::SetParameters_Request_(), &no_set, 10, 1.0)) << "an empty set changes nothing";
  EXPECT_TRUE(no_set.results().empty());
  srv::GetParameters_Request_ first_get;
  first_get.names({"controller.rollouts"});
  srv::GetParameters_Response_ first_value;
  ASSERT_TRUE(get->call_retry(first_get, &first_value, 10, 1.0));
  ASSERT_EQ(first_value.values().size(), 1u);
  EXPECT_EQ(first_value.values()[0].integer_value(), 32);
  EXPECT_EQ(get_value("costs.goal.cost_weight").double_value(), 5.0);
  ASSERT_TRUE(wait_until([&] { return matched_count(command_reader) >= 1; }));
  EXPECT_EQ(state(), kStateInactive);  // one more round trip with the command writer matched
  EXPECT_EQ(commands.count.load(), 0) << "no command before activation";
  EXPECT_EQ(bonds.count.load(), 0) << "no bond before activation";
  EXPECT_TRUE(transition(kTransitionActivate));
  ASSERT_TRUE(wait_until([&] { return commands.count.load() >= 3; }, 20)) << run.output();
  ASSERT_TRUE(wait_until([&] { return bonds.count.load() >= 3; }, 20));
  EXPECT_EQ(bonds.get().id(), "controller_server");
  EXPECT_TRUE(bonds.get().active());

  // Parameters while it commands: one good set, three refused ones.
  srv::SetParameters_Request_ sq;
  sq.parameters({double_param("costs.goal.cost_weight", 7.5), double_param("costs.goal.cost_weight", -1.0),
                 double_param("controller.lambda", 2.0), double_param("transport.bond_heartbeat_period", 1.0)});
  srv::SetParameters_Response_ sr;
  ASSERT_TRUE(set->call(sq, &sr, 10)) << run.output();
  ASSERT_EQ(sr.results().size(), 4u);
  EXPECT_TRUE(sr.results()[0].successful()) << sr.results()[0].reason();
  EXPECT_FALSE(sr.results()[1].successful());
  EXPECT_NE(sr.results()[1].reason().find("costs.goal.cost_weight"), std::string::npos) << sr.results()[1].reason();
  EXPECT_FALSE(sr.results()[2].successful());
  EXPECT_NE(sr.results()[2].reason().find("read-only"), std::string::npos) << sr.results()[2].reason();
  EXPECT_FALSE(sr.results()[3].successful());
  EXPECT_EQ(get_value("costs.goal.cost_weight").double_value(), 7.5);
  EXPECT_EQ(get_value("controller.lambda").double_value(), 0.02) << "unchanged";

  EXPECT_TRUE(transition(kTransitionDeactivate));
  ASSERT_TRUE(wait_until([&] { return !bonds.get().active(); }, 20)) << "the bond ends on deactivation";
  EXPECT_TRUE(transition(kTransitionInactiveShutdown));
  const int rc = run.wait();
  EXPECT_EQ(rc, 0) << run.output();
  std::ifstream in(out / "run" / "summary.json");
  ASSERT_TRUE(in.good()) << run.output();
  const nlohmann::json s = nlohmann::json::parse(in, nullptr, false);
  ASSERT_FALSE(s.is_discarded());
  EXPECT_EQ(s.value("stop_reason", ""), "lifecycle shutdown");
  const auto& m = s["metrics"];
  EXPECT_EQ(m.value("ros2_parameter_sets_accepted", -1.0), 1.0);
  EXPECT_EQ(m.value("ros2_parameter_sets_refused", -1.0), 3.0);
  EXPECT_GE(m.value("ros2_lifecycle_refused", -1.0), 1.0);  // more if a refused call's reply was lost and repeated
  // The run's summary is written while the node shuts down (the pipeline goes in on_shutdown).
  EXPECT_EQ(m.value("ros2_lifecycle_state", -1.0), static_cast<double>(kStateShuttingDown));
  EXPECT_GE(m.value("ros2_bond_heartbeats", -1.0), 3.0);
  EXPECT_EQ(m.value("ros2_requests_dropped_queue_full", -1.0), 0.0);
}

// follow_path through mppi_run: this test plays Nav2's behaviour tree and the
// robot's odometry (standing at the origin). A goal while inactive is
// rejected; after activation no command goes out until a goal executes; an
// empty path ends with INVALID_PATH; a path ending next to the robot succeeds
// (the robot's position comes from the controller's iterations); a far one
// executes (commands flow, feedback gives the distance) until it is canceled.
TEST(Ros2Node, MppiRunServesFollowPath) {
  const char* config = R"(
controller: {rollouts: 32, horizon: 10, dt: 0.05, rate: 20, threads: 1, seed: 1}
dynamics: {plugin: diff_drive}
sampler: {plugin: gaussian, params: {sigma: [0.2, 0.2]}}
smoother: {plugin: none}
costs:
  - {name: goal, plugin: goal, params: {cost_weight: 5.0, threshold_to_consider: 1000.0}}
transport:
  plugin: dds
  params: {domain_id: 147, node_name: controller_server, lifecycle: true, follow_path: true, wait_for_state: 0,
           frame_id: map, child_frame_id: base_link, path_rate: 0, rollouts_rate: 0, diagnostics_rate: 0}
mission: {start: [0, 0, 0], goals: [[3, 0, 0]], timeout: 1000}
reference: {plugin: path}
run: {duration: 60, plots: false, save_maps: false}
)";
  namespace nav2 = nav2_msgs::action::dds_;
  namespace am = action_msgs::srv::dds_;
  const std::string bin = MPPI_TEST_BINARY_DIR;
  const fs::path out = fs::path(bin) / "tests" / "ros2_follow_path";
  fs::remove_all(out);
  fs::create_directories(out);
  { std::ofstream(out / "node.yaml") << config; }

  NodeOptions o;
  o.domain_id = 147;
  o.node_name = "bt_navigator";
  o.loopback_only = true;
  std::string err;
  auto node = Node::create(o, &err);
  ASSERT_TRUE(node) << err;
  Collector<actuator_msgs::msg::dds_::Actuators_> commands;
  Collector<nav2::FollowPath_FeedbackMessage_> feedback;
  auto* command_reader = node->make_reader<actuator_msgs::msg::dds_::Actuators_PubSubType>(
      "command/motor_speed", QosSpec(), &commands, &err);
  ASSERT_TRUE(command_reader) << err;
  ASSERT_TRUE(node->make_reader<nav2::FollowPath_FeedbackMessage_PubSubType>("follow_path/_action/feedback",
                                                                             services_qos(), &feedback, &err));
  auto* odom = node->make_writer<nav_msgs::msg::dds_::Odometry_PubSubType>("odom", QosSpec(), &err);
  ASSERT_TRUE(odom) << err;
  auto change = ServiceClient<lc_srv::ChangeState_Request_PubSubType, lc_srv::ChangeState_Response_PubSubType>::create(
      node.get(), "/controller_server/change_state", &err);
  auto send = ServiceClient<nav2::FollowPath_SendGoal_Request_PubSubType,
                            nav2::FollowPath_SendGoal_Response_PubSubType>::create(
      node.get(), "follow_path/_action/send_goal", &err);
  auto result = ServiceClient<nav2::FollowPath_GetResult_Request_PubSubType,
                              nav2::FollowPath_GetResult_Response_PubSubType>::create(
      node.get(), "follow_path/_action/get_result", &err);
  auto cancel = ServiceClient<am::CancelGoal_Request_PubSubType, am::CancelGoal_Response_PubSubType>::create(
      node.get(), "follow_path/_action/cancel_goal", &err);
  ASSERT_TRUE(change && send && result && cancel) << err;

  Child run("timeout -k 5 90 " + bin + "/bin/mppi_run " + (out / "node.yaml").string() + " --output " +
            (out / "run").string() + " --quiet --no-plots");
  ASSERT_TRUE(run.started());
  StandingRobot robot(odom, "map");

  ASSERT_TRUE(change->wait_for_service(30)) << run.output();
  auto lifecycle = [&](std::uint8_t t) {
    lc_srv::ChangeState_Request_ rq;
    rq.transition().id(t);
    lc_srv::ChangeState_Response_ r;
    EXPECT_TRUE(change->call_retry(rq, &r, 2, 60.0));  // configure builds the pipeline
    return r.success();
  };
  ASSERT_TRUE(lifecycle(kTransitionConfigure)) << run.output();  // builds the pipeline: the action comes up
  ASSERT_TRUE(send->wait_for_service(30) && result->wait_for_service(10) && cancel->wait_for_service(10))
      << run.output();
  auto make_goal = [](std::uint8_t id, std::vector<std::array<double, 2>> xy) {
    nav2::FollowPath_SendGoal_Request_ g;
    g.goal_id().uuid().fill(0);
    g.goal_id().uuid()[0] = id;
    g.goal().path().header().frame_id("map");
    for (const auto& q : xy) {
      geometry_msgs::msg::dds_::PoseStamped_ ps;
      ps.header().frame_id("map");
      ps.pose().position().x(q[0]);
      ps.pose().position().y(q[1]);
      ps.pose().orientation().w(1.0);
      g.goal().path().poses().push_back(ps);
    }
    return g;
  };
  auto result_of = [&](std::uint8_t id) {
    nav2::FollowPath_GetResult_Request_ rq;
    rq.goal_id().uuid().fill(0);
    rq.goal_id().uuid()[0] = id;
    nav2::FollowPath_GetResult_Response_ r;
    EXPECT_TRUE(result->call_retry(rq, &r, 20, 1.0));  // a repeated get_result is harmless
    return r;
  };
  // First calls may be repeated (ServiceClient::call_retry).
  nav2::FollowPath_SendGoal_Response_ sr;
  ASSERT_TRUE(send->call_retry(make_goal(1, {{1, 0}}), &sr, 10, 1.0)) << run.output();
  EXPECT_FALSE(sr.accepted()) << "a goal while the node is inactive is rejected";
  am::CancelGoal_Response_ cr;
  ASSERT_TRUE(cancel->call_retry(am::CancelGoal_Request_(), &cr, 10, 1.0));
  ASSERT_TRUE(lifecycle(kTransitionActivate));
  ASSERT_TRUE(wait_until([&] { return matched_count(command_reader) >= 1; }));
  EXPECT_EQ(result_of(1).status(), kGoalUnknown) << "a rejected goal is not kept";
  EXPECT_EQ(commands.count.load(), 0) << "active, but no goal: no command";

  ASSERT_TRUE(send->call(make_goal(2, {}), &sr, 10));
  EXPECT_TRUE(sr.accepted());
  auto r = result_of(2);
  EXPECT_EQ(r.status(), kGoalAborted);
  EXPECT_EQ(r.result().error_code(), kFollowPathInvalidPath);

  ASSERT_TRUE(send->call(make_goal(3, {{0.05, 0}, {0.1, 0}}), &sr, 10));
  EXPECT_TRUE(sr.accepted());
  r = result_of(3);
  EXPECT_EQ(r.status(), kGoalSucceeded) << r.result().error_msg();

  ASSERT_TRUE(send->call(make_goal(4, {{1, 0}, {3, 0}, {5, 0}}), &sr, 10));
  EXPECT_TRUE(sr.accepted());
  ASSERT_TRUE(wait_until([&] { return commands.count.load() >= 3; }, 20)) << "commands while the goal executes";
  ASSERT_TRUE(wait_until([&] {
    const auto f = feedback.get();
    return f.goal_id().uuid()[0] == 4 && std::fabs(f.feedback().distance_to_goal() - 5.0f) < 0.3f;
  }, 20)) << "feedback: about 5 m to go";
  am::CancelGoal_Request_ cq;
  cq.goal_info().goal_id().uuid().fill(0);
  cq.goal_info().goal_id().uuid()[0] = 4;
  ASSERT_TRUE(cancel->call(cq, &cr, 10));
  EXPECT_EQ(cr.return_code(), 0);
  r = result_of(4);
  EXPECT_EQ(r.status(), kGoalCanceled);

  lc_srv::ChangeState_Request_ down;
  down.transition().id(kTransitionActiveShutdown);
  lc_srv::ChangeState_Response_ dr;
  ASSERT_TRUE(change->call(down, &dr, 60));
  EXPECT_TRUE(dr.success());
  EXPECT_EQ(run.wait(), 0) << run.output();
  std::ifstream in(out / "run" / "summary.json");
  const nlohmann::json s = nlohmann::json::parse(in, nullptr, false);
  ASSERT_FALSE(s.is_discarded()) << run.output();
  const auto& m = s["metrics"];
  EXPECT_GE(m.value("follow_path_goals_rejected", -1.0), 1.0);
  EXPECT_EQ(m.value("follow_path_goals_invalid", -1.0), 1.0);
  EXPECT_EQ(m.value("follow_path_goals_succeeded", -1.0), 1.0);
}

// configure builds the pipeline from the YAML file as it is on disk (domain
// 166): a value set through set_parameters is not kept across cleanup (the
// file's value comes back); a YAML with an error fails configure (back to
// unconfigured, on_configure_failure on transition_event, one line naming
// file:line:col) and the process goes on; the fixed file builds the new
// pipeline. Then the file turns on lock-step with no simulator on the domain:
// the transport fails (no clock), the loop ends on its own, and the node goes
// through errorprocessing (on_error) to unconfigured; configured again from a
// good file it runs, and shutdown ends the process with exit code 0.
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
  bool has(int id, int start, int goal) {
    std::lock_guard<std::mutex> lk(mu);
    for (const auto& e : seen)
      if (e[0] == id && e[1] == start && e[2] == goal) return true;
    return false;
  }
};
std::string node_yaml(const std::string& controller, const std::string& transport_extra) {
  return "controller: {" + controller + "}\n"
         "dynamics: {plugin: diff_drive}\n"
         "sampler: {plugin: gaussian, params: {sigma: [0.2, 0.2]}}\n"
         "smoother: {plugin: none}\n"
         "costs:\n"
         "  - {name: goal, plugin: goal, params: {cost_weight: 5.0, threshold_to_consider: 1000.0}}\n"
         "transport:\n"
         "  plugin: dds\n"
         "  params: {domain_id: 166, node_name: controller_server, lifecycle: true, wait_for_state: 0,\n"
         "           path_rate: 0, rollouts_rate: 0, diagnostics_rate: 0" + transport_extra + "}\n"
         "mission: {start: [0, 0, 0], goals: [[3, 0, 0]], timeout: 1000}\n"
         "reference: {plugin: goal_sequence, params: {yaw_mode: goal, land: false}}\n"
         "run: {duration: 0, plots: false, save_maps: false}\n";
}
}  // namespace

TEST(Ros2Node, ConfigureRebuildsFromTheFileAndErrorsGoThroughErrorProcessing) {
  const std::string bin = MPPI_TEST_BINARY_DIR;
  const fs::path out = fs::path(bin) / "tests" / "ros2_node_rebuild";
  fs::remove_all(out);
  fs::create_directories(out);
  const fs::path yaml = out / "node.yaml";
  const std::string base = "rollouts: 32, horizon: 10, dt: 0.05, rate: 20, threads: 1, seed: 1";
  auto write = [&](const std::string& text) { std::ofstream(yaml, std::ios::trunc) << text; };
  write(node_yaml(base, ""));

  NodeOptions o;
  o.domain_id = 166;
  o.node_name = "lifecycle_manager";
  o.loopback_only = true;
  std::string err;
  auto node = Node::create(o, &err);
  ASSERT_TRUE(node) << err;
  Events events;
  ASSERT_TRUE(node->make_reader<lc::TransitionEvent_PubSubType>("/controller_server/transition_event",
                                                                services_qos(), &events, &err)) << err;
  auto change = ServiceClient<lc_srv::ChangeState_Request_PubSubType, lc_srv::ChangeState_Response_PubSubType>::create(
      node.get(), "/controller_server/change_state", &err);
  auto get_state = ServiceClient<lc_srv::GetState_Request_PubSubType, lc_srv::GetState_Response_PubSubType>::create(
      node.get(), "/controller_server/get_state", &err);
  ASSERT_TRUE(change && get_state) << err;

  Child run("timeout -k 5 120 " + bin + "/bin/mppi_run " + yaml.string() + " --output " + (out / "run").string() +
            " --quiet --no-plots");
  ASSERT_TRUE(run.started());
  ASSERT_TRUE(change->wait_for_service(30) && get_state->wait_for_service(10)) << run.output();
  auto state = [&] {
    lc_srv::GetState_Response_ r;
    EXPECT_TRUE(get_state->call_retry(lc_srv::GetState_Request_(), &r, 10, 1.0));
    return r.current_state().id();
  };
  auto transition = [&](std::uint8_t id) {
    lc_srv::ChangeState_Request_ rq;
    rq.transition().id(id);
    lc_srv::ChangeState_Response_ r;
    EXPECT_TRUE(change->call_retry(rq, &r, 2, 60.0)) << int(id) << "\n" << run.output();  // configure builds a pipeline
    return r.success();
  };
  // Parameter clients of each pipeline's services (new servers: the first call may be repeated).
  auto get_value = [&](const std::string& name) {
    auto get = ServiceClient<srv::GetParameters_Request_PubSubType, srv::GetParameters_Response_PubSubType>::create(
        node.get(), "/controller_server/get_parameters", &err, parameters_qos());
    EXPECT_TRUE(get && get->wait_for_service(20));
    srv::GetParameters_Request_ rq;
    rq.names({name});
    srv::GetParameters_Response_ r;
    EXPECT_TRUE(get->call_retry(rq, &r, 10, 1.0));
    return r.values().empty() ? rcl::ParameterValue_() : r.values()[0];
  };

  EXPECT_EQ(state(), kStateUnconfigured);
  ASSERT_TRUE(transition(kTransitionConfigure)) << run.output();
  EXPECT_EQ(get_value("controller.rollouts").integer_value(), 32);
  {
    auto set = ServiceClient<srv::SetParameters_Request_PubSubType, srv::SetParameters_Response_PubSubType>::create(
        node.get(), "/controller_server/set_parameters", &err, parameters_qos());
    ASSERT_TRUE(set && set->wait_for_service(20));
    srv::SetParameters_Request_ sq;
    sq.parameters({double_param("costs.goal.cost_weight", 7.5)});
    srv::SetParameters_Response_ sr;
    ASSERT_TRUE(set->call_retry(sq, &sr, 10, 1.0));
    ASSERT_EQ(sr.results().size(), 1u);
    EXPECT_TRUE(sr.results()[0].successful()) << sr.results()[0].reason();
  }
  EXPECT_EQ(get_value("costs.goal.cost_weight").double_value(), 7.5);
  ASSERT_TRUE(transition(kTransitionCleanup));
  EXPECT_EQ(state(), kStateUnconfigured);

  // An error in the file: configure fails, back to unconfigured, the process goes on.
  write(node_yaml("rollouts: -4, horizon: 10, dt: 0.05, rate: 20, threads: 1, seed: 1", ""));
  EXPECT_FALSE(transition(kTransitionConfigure));
  EXPECT_EQ(state(), kStateUnconfigured);
  ASSERT_TRUE(wait_until([&] { return events.has(11, kStateConfiguring, kStateUnconfigured); }));
  ASSERT_TRUE(wait_until([&] { return run.output_contains("node.yaml:1:"); })) << run.output();
  EXPECT_NE(run.output().find("controller.rollouts"), std::string::npos) << run.output();

  // The fixed file, with other values: the new pipeline (and the file's weight, not the one set before).
  write(node_yaml("rollouts: 48, horizon: 10, dt: 0.05, rate: 20, threads: 1, seed: 1", ""));
  ASSERT_TRUE(transition(kTransitionConfigure)) << run.output();
  EXPECT_EQ(state(), kStateInactive);
  EXPECT_EQ(get_value("controller.rollouts").integer_value(), 48);
  EXPECT_EQ(get_value("costs.goal.cost_weight").double_value(), 5.0);
  EXPECT_TRUE(run.output_contains("costs.goal.cost_weight = 7.5")) << run.output();
  ASSERT_TRUE(transition(kTransitionCleanup));

  // A transport that fails: lock-step, and no simulator on the domain. The loop ends on its own:
  // errorprocessing, on_error, unconfigured (whether activate came before the failure or after).
  write(node_yaml(base, ", lockstep: true, lockstep_timeout: 2"));
  ASSERT_TRUE(transition(kTransitionConfigure)) << run.output();
  transition(kTransitionActivate);
  ASSERT_TRUE(wait_until([&] { return events.has(kTransitionOnErrorSuccess, kStateErrorProcessing,
                                                 kStateUnconfigured); }, 30)) << run.output();
  EXPECT_TRUE(events.has(kTransitionCallbackError, kStateActive, kStateErrorProcessing) ||
              events.has(kTransitionCallbackError, kStateInactive, kStateErrorProcessing) ||
              events.has(32, kStateActivating, kStateErrorProcessing)) << run.output();
  EXPECT_EQ(state(), kStateUnconfigured);
  EXPECT_TRUE(run.output_contains("lock-step")) << run.output();

  // The node goes on: a good file configures and activates again, shutdown ends the process.
  write(node_yaml(base, ""));
  ASSERT_TRUE(transition(kTransitionConfigure)) << run.output();
  ASSERT_TRUE(transition(kTransitionActivate)) << run.output();
  EXPECT_EQ(state(), kStateActive);
  ASSERT_TRUE(transition(kTransitionActiveShutdown));
  EXPECT_EQ(run.wait(), 0) << run.output();
  std::ifstream in(out / "run" / "summary.json");
  const nlohmann::json s = nlohmann::json::parse(in, nullptr, false);
  ASSERT_FALSE(s.is_discarded()) << run.output();
  EXPECT_EQ(s.value("stop_reason", ""), "lifecycle shutdown");
  EXPECT_EQ(s["config"]["controller"].value("rollouts", 0), 32);
}

namespace {

// The fastest vx of the cmd_vel Twists and the fastest speed along the
// optimal trajectories (nav_msgs/Path, poses dt apart) received in the
// current phase; phase -1 records nothing.
struct SpeedRecorder {
  std::atomic<int> phase{-1};
  std::mutex mu;
  double max_cmd[2] = {0, 0}, max_path[2] = {0, 0};
  int cmds[2] = {0, 0}, paths[2] = {0, 0};
  std::array<double, 2> first_pose{0, 0};  // of the last optimal trajectory
  double dt = 0.05;
  struct Cmd : eprosima::fastdds::dds::DataReaderListener {
    SpeedRecorder* s = nullptr;
    void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
      geometry_msgs::msg::dds_::Twist_ m;
      eprosima::fastdds::dds::SampleInfo info;
      while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        const int ph = s->phase.load();
        if (!info.valid_data || ph < 0) continue;
        std::lock_guard<std::mutex> lk(s->mu);
        s->max_cmd[ph] = std::max(s->max_cmd[ph], std::fabs(m.linear().x()));
        ++s->cmds[ph];
      }
    }
  } cmd;
  struct Path : eprosima::fastdds::dds::DataReaderListener {
    SpeedRecorder* s = nullptr;
    void on_data_available(eprosima::fastdds::dds::DataReader* r) override {
      nav_msgs::msg::dds_::Path_ m;
      eprosima::fastdds::dds::SampleInfo info;
      while (r->take_next_sample(&m, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data || m.poses().empty()) continue;
        const int ph = s->phase.load();
        std::lock_guard<std::mutex> lk(s->mu);
        s->first_pose = {m.poses()[0].pose().position().x(), m.poses()[0].pose().position().y()};
        if (ph < 0) continue;
        for (std::size_t i = 1; i < m.poses().size(); ++i) {
          const auto& a = m.poses()[i - 1].pose().position();
          const auto& b = m.poses()[i].pose().position();
          s->max_path[ph] = std::max(s->max_path[ph], std::hypot(b.x() - a.x(), b.y() - a.y()) / s->dt);
        }
        ++s->paths[ph];
      }
    }
  } path;
  SpeedRecorder() { cmd.s = path.s = this; }
};

}  // namespace

// mppi_run as Nav2's controller_server with TF: odom is at map (1, 0) turned by
// 90 degrees (/tf_static), the robot stands at the odom origin. A follow_path
// goal in odom is transformed into map (feedback measures to its end there);
// one in a frame TF does not know ends with TF_ERROR. Nav2's speed limit of
// 0.3 m/s bounds both the published cmd_vel and the optimizer's trajectories
// (published on the optimal path topic); lifted (0), the full 0.5 m/s returns.
TEST(Ros2Node, MppiRunTransformsFollowPathAndHonoursTheSpeedLimit) {
  const char* config = R"(
controller: {rollouts: 64, horizon: 20, dt: 0.05, rate: 20, threads: 1, seed: 1}
dynamics: {plugin: diff_drive}
sampler: {plugin: gaussian, params: {sigma: [0.2, 0.4]}}
smoother: {plugin: none}
costs:
  - {name: constraint, plugin: constraint}
  - {name: goal, plugin: goal, params: {cost_weight: 20.0, threshold_to_consider: 1000.0}}
transport:
  plugin: dds
  params: {domain_id: 161, node_name: controller_server, lifecycle: true, follow_path: true, progress_time: 100,
           wait_for_state: 0, command_type: twist, tf: true, global_frame: map, frame_id: odom,
           child_frame_id: base_link, speed_limit_topic: speed_limit, optimal_path_topic: optimal_trajectory,
           path_rate: 20, rollouts_rate: 0, diagnostics_rate: 0}
mission: {start: [0, 0, 0], goals: [[3, 0, 0]], timeout: 1000, max_speed: 1.0}
reference: {plugin: path}
run: {duration: 60, plots: false, save_maps: false}
)";
  namespace nav2 = nav2_msgs::action::dds_;
  const std::string bin = MPPI_TEST_BINARY_DIR;
  const fs::path out = fs::path(bin) / "tests" / "ros2_follow_path_tf";
  fs::remove_all(out);
  fs::create_directories(out);
  { std::ofstream(out / "node.yaml") << config; }

  NodeOptions o;
  o.domain_id = 161;
  o.node_name = "nav2";
  o.loopback_only = true;
  std::string err;
  auto node = Node::create(o, &err);
  ASSERT_TRUE(node) << err;
  SpeedRecorder rec;
  Collector<nav2::FollowPath_FeedbackMessage_> feedback;
  auto* cmd_r = node->make_reader<geometry_msgs::msg::dds_::Twist_PubSubType>("cmd_vel", QosSpec(), &rec.cmd, &err);
  auto* path_r =
      node->make_reader<nav_msgs::msg::dds_::Path_PubSubType>("optimal_trajectory", QosSpec(), &rec.path, &err);
  ASSERT_TRUE(cmd_r && path_r) << err;
  ASSERT_TRUE(node->make_reader<nav2::FollowPath_FeedbackMessage_PubSubType>("follow_path/_action/feedback",
                                                                             services_qos(), &feedback, &err));
  auto* odom = node->make_writer<nav_msgs::msg::dds_::Odometry_PubSubType>("odom", QosSpec(), &err);
  auto* limit_w = node->make_writer<nav2_msgs::msg::dds_::SpeedLimit_PubSubType>("speed_limit", QosSpec(), &err);
  QosSpec latched;
  latched.depth = 100;
  latched.transient_local = true;
  auto* tfs = node->make_writer<tf2_msgs::msg::dds_::TFMessage_PubSubType>("/tf_static", latched, &err);
  ASSERT_TRUE(odom && limit_w && tfs) << err;
  {
    tf2_msgs::msg::dds_::TFMessage_ m;
    geometry_msgs::msg::dds_::TransformStamped_ ts;
    ts.header().frame_id("map");
    ts.child_frame_id("odom");
    ts.transform().translation().x(1.0);
    ts.transform().rotation().z(std::sin(M_PI / 4));
    ts.transform().rotation().w(std::cos(M_PI / 4));
    m.transforms().push_back(ts);
    ASSERT_TRUE(tfs->write(&m));  // latched: the controller gets it when it joins
  }
  auto change = ServiceClient<lc_srv::ChangeState_Request_PubSubType, lc_srv::ChangeState_Response_PubSubType>::create(
      node.get(), "/controller_server/change_state", &err);
  auto send = ServiceClient<nav2::FollowPath_SendGoal_Request_PubSubType,
                            nav2::FollowPath_SendGoal_Response_PubSubType>::create(
      node.get(), "follow_path/_action/send_goal", &err);
  auto result = ServiceClient<nav2::FollowPath_GetResult_Request_PubSubType,
                              nav2::FollowPath_GetResult_Response_PubSubType>::create(
      node.get(), "follow_path/_action/get_result", &err);
  ASSERT_TRUE(change && send && result) << err;

  Child run("timeout -k 5 90 " + bin + "/bin/mppi_run " + (out / "node.yaml").string() + " --output " +
            (out / "run").string() + " --quiet --no-plots");
  ASSERT_TRUE(run.started());
  StandingRobot robot(odom, "odom");

  // The lifecycle services come up with the process; follow_path with the pipeline (configure).
  ASSERT_TRUE(change->wait_for_service(30)) << run.output();
  for (std::uint8_t t : {kTransitionConfigure, kTransitionActivate}) {
    lc_srv::ChangeState_Request_ rq;
    rq.transition().id(t);
    lc_srv::ChangeState_Response_ r;
    ASSERT_TRUE(change->call_retry(rq, &r, 10, 1.0));
    EXPECT_TRUE(r.success()) << static_cast<int>(t);
  }
  ASSERT_TRUE(send->wait_for_service(30) && result->wait_for_service(10)) << run.output();
  ASSERT_TRUE(wait_until([&] {
    return matched_count(limit_w) >= 1 && matched_count(cmd_r) >= 1 && matched_count(path_r) >= 1;
  })) << run.output();
  nav2_msgs::msg::dds_::SpeedLimit_ lim;
  lim.percentage(false);
  lim.speed_limit(0.3);
  ASSERT_TRUE(limit_w->write(&lim));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the limit is in before the goal

  auto make_goal = [](std::uint8_t id, const std::string& frame, std::vector<std::array<double, 2>> xy) {
    nav2::FollowPath_SendGoal_Request_ g;
    g.goal_id().uuid().fill(0);
    g.goal_id().uuid()[0] = id;
    g.goal().path().header().frame_id(frame);
    for (const auto& q : xy) {
      geometry_msgs::msg::dds_::PoseStamped_ ps;
      ps.pose().position().x(q[0]);
      ps.pose().position().y(q[1]);
      ps.pose().orientation().w(1.0);
      g.goal().path().poses().push_back(ps);
    }
    return g;
  };
  auto result_of = [&](std::uint8_t id) {
    nav2::FollowPath_GetResult_Request_ rq;
    rq.goal_id().uuid().fill(0);
    rq.goal_id().uuid()[0] = id;
    nav2::FollowPath_GetResult_Response_ r;
    EXPECT_TRUE(result->call_retry(rq, &r, 20, 1.0));
    return r;
  };
  nav2::FollowPath_SendGoal_Response_ sr;
  ASSERT_TRUE(send->call_retry(make_goal(1, "camera", {{1, 0}}), &sr, 10, 1.0));
  EXPECT_TRUE(sr.accepted());
  auto r = result_of(1);
  EXPECT_EQ(r.result().error_code(), kFollowPathTfError);
  EXPECT_NE(r.result().error_msg().find("'camera' cannot be brought into 'map'"), std::string::npos)
      << r.result().error_msg();

  // Straight ahead of the robot in odom: (4, 0) in odom is (1, 4) in map, 4 m from the robot
  // (untransformed, (4, 0) in map would be 3 m away).
  rec.phase = 0;
  ASSERT_TRUE(send->call(make_goal(2, "odom", {{0.5, 0}, {2, 0}, {4, 0}}), &sr, 10));
  EXPECT_TRUE(sr.accepted());
  ASSERT_TRUE(wait_until([&] {
    const auto f = feedback.get();
    return f.goal_id().uuid()[0] == 2 && std::fabs(f.feedback().distance_to_goal() - 4.0f) < 0.05f;
  }, 20)) << "feedback: 4 m to the path's end in map";
  ASSERT_TRUE(wait_until([&] {
    std::lock_guard<std::mutex> lk(rec.mu);
    return rec.cmds[0] >= 30 && rec.paths[0] >= 30;
  }, 30)) << run.output();
  rec.phase = -1;
  lim.speed_limit(0.0);  // lifted
  ASSERT_TRUE(limit_w->write(&lim));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  rec.phase = 1;
  ASSERT_TRUE(wait_until([&] {
    std::lock_guard<std::mutex> lk(rec.mu);
    return rec.cmds[1] >= 40 && rec.paths[1] >= 40;
  }, 30)) << run.output();
  rec.phase = -1;
  {
    std::lock_guard<std::mutex> lk(rec.mu);
    std::printf("[ speed limit ] 0.3 m/s: cmd_vel max %.4f, trajectories max %.4f (%d, %d); lifted: %.4f, %.4f\n",
                rec.max_cmd[0], rec.max_path[0], rec.cmds[0], rec.paths[0], rec.max_cmd[1], rec.max_path[1]);
    EXPECT_LE(rec.max_cmd[0], 0.3 + 1e-6) << "cmd_vel under the limit";
    EXPECT_GT(rec.max_cmd[0], 0.2) << "and moving";
    EXPECT_LE(rec.max_path[0], 0.3 + 1e-4) << "the optimizer's trajectories under the limit";
    EXPECT_GT(rec.max_cmd[1], 0.4) << "lifted: the full speed";
    EXPECT_GT(rec.max_path[1], 0.4);
    EXPECT_LE(rec.max_path[1], 0.5 + 1e-4);
    EXPECT_NEAR(rec.first_pose[0], 1.0, 1e-4) << "the trajectory starts at the robot's pose in map";
    EXPECT_NEAR(rec.first_pose[1], 0.0, 1e-4);
  }

  lc_srv::ChangeState_Request_ down;
  down.transition().id(kTransitionActiveShutdown);
  lc_srv::ChangeState_Response_ dr;
  ASSERT_TRUE(change->call(down, &dr, 10));
  EXPECT_TRUE(dr.success());
  EXPECT_EQ(run.wait(), 0) << run.output();
  std::ifstream in(out / "run" / "summary.json");
  const nlohmann::json s = nlohmann::json::parse(in, nullptr, false);
  ASSERT_FALSE(s.is_discarded()) << run.output();
  const auto& m = s["metrics"];
  EXPECT_EQ(m.value("follow_path_goals_invalid", -1.0), 1.0);
  EXPECT_EQ(m.value("nav2_speed_limits_received", -1.0), 2.0);
  EXPECT_EQ(m.value("nav2_speed_limit", -1.0), 0.0);
}
