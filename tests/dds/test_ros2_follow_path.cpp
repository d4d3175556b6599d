// Nav2's follow_path action (mppi/dds/ros2_follow_path.hpp on the generic
// action server) over Fast DDS on loopback, this test as Nav2's behaviour
// tree (an rclcpp_action client's calls, built from the official definitions
// with the service layer): rejection while the node may not command, invalid
// paths (empty, NaN, decreasing stamps, another frame) ending with Nav2's
// error codes, a goal that succeeds with get_result answered when it ends,
// feedback, preemption by a new goal, cancel (and cancel of unknown and ended
// goals), and a robot that makes no progress. Domains 146, 148, 149 (one per test:
// ctest runs the tests of this file as parallel processes).
#include <cmath>

#include "action_msgs/msg/GoalStatusArrayPubSubTypes.h"
#include "dds_test_util.hpp"
#include "mppi/dds/ros2_follow_path.hpp"

using namespace mppi_test;
using namespace mppi::dds;
namespace nav2 = nav2_msgs::action::dds_;
namespace am = action_msgs::srv::dds_;

namespace {

using SendClient = ServiceClient<nav2::FollowPath_SendGoal_Request_PubSubType, nav2::FollowPath_SendGoal_Response_PubSubType>;
using ResultClient =
    ServiceClient<nav2::FollowPath_GetResult_Request_PubSubType, nav2::FollowPath_GetResult_Response_PubSubType>;
using CancelClient = ServiceClient<am::CancelGoal_Request_PubSubType, am::CancelGoal_Response_PubSubType>;

nav_msgs::msg::dds_::Path_ path(std::vector<std::array<double, 2>> xy, const std::string& frame = "map") {
  nav_msgs::msg::dds_::Path_ p;
  p.header().frame_id(frame);
  for (const auto& q : xy) {
    geometry_msgs::msg::dds_::PoseStamped_ ps;
    ps.header().frame_id(frame);
    ps.pose().position().x(q[0]);
    ps.pose().position().y(q[1]);
    ps.pose().orientation().w(1.0);
    p.poses().push_back(ps);
  }
  return p;
}

nav2::FollowPath_SendGoal_Request_ goal(std::uint8_t id, const nav_msgs::msg::dds_::Path_& p) {
  nav2::FollowPath_SendGoal_Request_ g;
  g.goal_id().uuid().fill(0);
  g.goal_id().uuid()[0] = id;
  g.goal().path(p);
  g.goal().controller_id("FollowPath");
  return g;
}

struct Fixture {
  std::unique_ptr<Node> server_node, client_node;
  std::unique_ptr<ServiceHost> host;
  std::unique_ptr<FollowPathServer> fp;
  std::unique_ptr<SendClient> send;
  std::unique_ptr<ResultClient> result;
  std::unique_ptr<CancelClient> cancel;
  Collector<nav2::FollowPath_FeedbackMessage_> feedback;
  Collector<action_msgs::msg::dds_::GoalStatusArray_> status;
  std::atomic<bool> may_command{false};
  std::mutex mu;
  std::vector<std::vector<mppi::Pose>> handed;

  Fixture(int domain, FollowPathServer::Options o) {
    NodeOptions no;
    no.domain_id = domain;
    no.loopback_only = true;
    no.node_name = "controller_server";
    std::string err;
    server_node = Node::create(no, &err);
    no.node_name = "bt_navigator";
    client_node = Node::create(no, &err);
    EXPECT_TRUE(server_node && client_node) << err;
    host = std::make_unique<ServiceHost>(server_node.get());
    fp = std::make_unique<FollowPathServer>(
        o, [this] { return may_command.load(); },
        [this](const std::vector<mppi::Pose>& p) {
          std::lock_guard<std::mutex> lk(mu);
          handed.push_back(p);
        });
    EXPECT_TRUE(fp->attach(host.get(), &err)) << err;
    host->start();
    send = SendClient::create(client_node.get(), "/follow_path/_action/send_goal", &err);
    result = ResultClient::create(client_node.get(), "/follow_path/_action/get_result", &err);
    cancel = CancelClient::create(client_node.get(), "/follow_path/_action/cancel_goal", &err);
    EXPECT_TRUE(send && result && cancel) << err;
    EXPECT_TRUE(client_node->make_reader<nav2::FollowPath_FeedbackMessage_PubSubType>(
        "/follow_path/_action/feedback", services_qos(), &feedback, &err));
    QosSpec sq;
    sq.depth = 1;
    sq.transient_local = true;
    EXPECT_TRUE(client_node->make_reader<action_msgs::msg::dds_::GoalStatusArray_PubSubType>(
        "/follow_path/_action/status", sq, &status, &err));
    EXPECT_TRUE(send->wait_for_service(10) && result->wait_for_service(10) && cancel->wait_for_service(10));
    // The first call of each client may be repeated (ServiceClient::call_retry): an unknown goal's result
    // and a cancel of nothing, then a goal that is rejected (may_command is false).
    nav2::FollowPath_GetResult_Request_ rq;
    nav2::FollowPath_GetResult_Response_ rr;
    EXPECT_TRUE(result->call_retry(rq, &rr, 10, 1.0));
    EXPECT_EQ(rr.status(), kGoalUnknown);
    am::CancelGoal_Response_ cr;
    EXPECT_TRUE(cancel->call_retry(am::CancelGoal_Request_(), &cr, 10, 1.0));
    nav2::FollowPath_SendGoal_Response_ sr;
    EXPECT_TRUE(send->call_retry(goal(200, path({{1, 0}})), &sr, 10, 1.0));
    EXPECT_FALSE(sr.accepted()) << "rejected while the node may not command";
  }

  bool send_goal(std::uint8_t id, const nav_msgs::msg::dds_::Path_& p) {
    nav2::FollowPath_SendGoal_Response_ r;
    EXPECT_TRUE(send->call(goal(id, p), &r, 10));
    return r.accepted();
  }
  std::int64_t ask_result(std::uint8_t id) {
    nav2::FollowPath_GetResult_Request_ rq;
    rq.goal_id().uuid().fill(0);
    rq.goal_id().uuid()[0] = id;
    return result->send(rq);
  }
  nav2::FollowPath_GetResult_Response_ wait_result(std::int64_t call) {
    nav2::FollowPath_GetResult_Response_ r;
    EXPECT_TRUE(result->wait(call, &r, 20));
    return r;
  }
  nav2::FollowPath_GetResult_Response_ result_of(std::uint8_t id) { return wait_result(ask_result(id)); }
  am::CancelGoal_Response_ cancel_goal(std::uint8_t id) {
    am::CancelGoal_Request_ rq;
    rq.goal_info().goal_id().uuid().fill(0);
    rq.goal_info().goal_id().uuid()[0] = id;
    am::CancelGoal_Response_ r;
    EXPECT_TRUE(cancel->call(rq, &r, 10));
    return r;
  }
};

FollowPathServer::Options options() {
  FollowPathServer::Options o;
  o.frame_id = "map";
  o.goal_tolerance = 0.25;
  o.progress_radius = 0.5;
  o.progress_time = 60.0;  // no progress check unless a test asks for it
  o.feedback_period = 0.02;
  return o;
}

}  // namespace

TEST(Ros2FollowPath, InvalidPathsEndWithNav2ErrorCodes) {
  Fixture f(146, options());
  f.may_command = true;
  EXPECT_TRUE(f.send_goal(1, path({})));
  auto r = f.result_of(1);
  EXPECT_EQ(r.status(), kGoalAborted);
  EXPECT_EQ(r.result().error_code(), kFollowPathInvalidPath);
  EXPECT_NE(r.result().error_msg().find("empty"), std::string::npos);

  auto nan = path({{0, 0}, {1, 0}});
  nan.poses()[1].pose().position().y(std::nan(""));
  EXPECT_TRUE(f.send_goal(2, nan));
  r = f.result_of(2);
  EXPECT_EQ(r.result().error_code(), kFollowPathInvalidPath);
  EXPECT_NE(r.result().error_msg().find("pose 1"), std::string::npos) << r.result().error_msg();

  auto back = path({{0, 0}, {1, 0}, {2, 0}});
  back.poses()[1].header().stamp().sec(20);
  back.poses()[2].header().stamp().sec(10);
  EXPECT_TRUE(f.send_goal(3, back));
  r = f.result_of(3);
  EXPECT_EQ(r.result().error_code(), kFollowPathInvalidPath);
  EXPECT_NE(r.result().error_msg().find("must not decrease"), std::string::npos) << r.result().error_msg();

  EXPECT_TRUE(f.send_goal(4, path({{1, 0}}, "odom")));
  r = f.result_of(4);
  EXPECT_EQ(r.result().error_code(), kFollowPathTfError);
  EXPECT_NE(r.result().error_msg().find("'odom'"), std::string::npos) << r.result().error_msg();

  EXPECT_EQ(f.fp->goals_invalid(), 4u);
  EXPECT_FALSE(f.fp->executing());
  std::lock_guard<std::mutex> lk(f.mu);
  EXPECT_TRUE(f.handed.empty()) << "no invalid path reaches the controller";
}

TEST(Ros2FollowPath, OrientationsComeOutUnitWhateverTheirScale) {
  // Components whose squares overflow (1e200) or vanish (1e-200), a plain
  // unnormalised one and an all-zero (unset) one: each pose handed on carries
  // a unit quaternion pointing the same way.
  auto p = path({{0, 0}, {1, 0}, {2, 0}, {3, 0}});
  auto set = [&](std::size_t i, double x, double y, double z, double w) {
    auto& q = p.poses()[i].pose().orientation();
    q.x(x);
    q.y(y);
    q.z(z);
    q.w(w);
  };
  set(0, 0, 0, 1e200, 1e200);
  set(1, 0, 0, 1e-200, 1e-200);
  set(2, 0, 0, 0, 4);
  set(3, 0, 0, 0, 0);
  std::vector<mppi::Pose> out;
  std::uint16_t code = 0;
  std::string why;
  ASSERT_TRUE(follow_path_check(p, "map", &out, &code, &why)) << why;
  ASSERT_EQ(out.size(), 4u);
  const double h = std::sqrt(0.5);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_NEAR(out[i].orientation[2], h, 1e-12) << "pose " << i;
    EXPECT_NEAR(out[i].orientation[3], h, 1e-12) << "pose " << i;
    EXPECT_NEAR(out[i].yaw(), M_PI / 2, 1e-12) << "pose " << i;
  }
  for (std::size_t i = 2; i < 4; ++i) {
    EXPECT_EQ(out[i].orientation[2], 0.0) << "pose " << i;
    EXPECT_EQ(out[i].orientation[3], 1.0) << "pose " << i;
  }
}

TEST(Ros2FollowPath, GoalSucceedsPreemptsAndCancels) {
  Fixture f(148, options());
  f.may_command = true;
  f.fp->update_pose(1.0, {0, 0, 0});
  // Goal 1: executing, its result asked for at once (answered when it ends).
  ASSERT_TRUE(f.send_goal(1, path({{0, 0}, {1, 0}, {2, 0}})));
  const auto pending = f.ask_result(1);
  ASSERT_TRUE(wait_until([&] { return f.fp->executing(); }));
  {
    std::lock_guard<std::mutex> lk(f.mu);
    ASSERT_EQ(f.handed.size(), 1u);
    ASSERT_EQ(f.handed[0].size(), 3u);
    EXPECT_EQ(f.handed[0][2].position[0], 2.0);
  }
  ASSERT_TRUE(wait_until([&] {
    return f.feedback.count.load() > 0 && std::fabs(f.feedback.get().feedback().distance_to_goal() - 2.0f) < 1e-6f;
  })) << "feedback from the pose at the start";
  f.fp->update_pose(2.0, {1, 0, 0});
  ASSERT_TRUE(wait_until([&] {
    const auto m = f.feedback.get();
    return f.feedback.count.load() > 0 && std::fabs(m.feedback().distance_to_goal() - 1.0f) < 1e-6f;
  })) << "feedback: distance from the robot to the path's end";
  EXPECT_NEAR(f.feedback.get().feedback().speed(), 1.0, 1e-6) << "1 m in 1 s";
  EXPECT_EQ(f.feedback.get().goal_id().uuid()[0], 1);
  f.fp->update_pose(3.0, {1.9, 0.1, 0});
  auto r = f.wait_result(pending);
  EXPECT_EQ(r.status(), kGoalSucceeded);
  EXPECT_EQ(r.result().error_code(), kFollowPathNone);
  EXPECT_FALSE(f.fp->executing());

  // Goal 2 is preempted by goal 3.
  ASSERT_TRUE(f.send_goal(2, path({{5, 0}})));
  ASSERT_TRUE(wait_until([&] { return f.fp->executing(); }));
  const auto pending2 = f.ask_result(2);
  ASSERT_TRUE(f.send_goal(3, path({{0, 5}})));
  r = f.wait_result(pending2);
  EXPECT_EQ(r.status(), kGoalAborted);
  EXPECT_NE(r.result().error_msg().find("preempted"), std::string::npos);
  ASSERT_TRUE(wait_until([&] { return f.fp->executing(); }));
  {
    std::lock_guard<std::mutex> lk(f.mu);
    ASSERT_EQ(f.handed.size(), 3u);
    EXPECT_EQ(f.handed[2][0].position[1], 5.0);
  }

  // Goal 3 is canceled; a cancel of an unknown goal and of an ended one says so.
  const auto pending3 = f.ask_result(3);
  auto c = f.cancel_goal(3);
  EXPECT_EQ(c.return_code(), 0);
  ASSERT_EQ(c.goals_canceling().size(), 1u);
  r = f.wait_result(pending3);
  EXPECT_EQ(r.status(), kGoalCanceled);
  EXPECT_FALSE(f.fp->executing());
  EXPECT_EQ(f.cancel_goal(99).return_code(), 2) << "ERROR_UNKNOWN_GOAL_ID";
  EXPECT_EQ(f.cancel_goal(1).return_code(), 3) << "ERROR_GOAL_TERMINATED";
  // A goal id in use is refused; the status array lists the goals kept.
  EXPECT_FALSE(f.send_goal(1, path({{1, 1}})));
  ASSERT_TRUE(wait_until([&] { return f.status.get().status_list().size() >= 3; }));
  EXPECT_EQ(f.fp->goals_succeeded(), 1u);

  // Not commanding (e.g. deactivated): new goals are rejected.
  f.may_command = false;
  EXPECT_FALSE(f.send_goal(5, path({{1, 1}})));
}

TEST(Ros2FollowPath, NoProgressAborts) {
  auto o = options();
  o.progress_time = 0.2;
  Fixture f(149, o);
  f.may_command = true;
  f.fp->update_pose(1.0, {0, 0, 0});
  ASSERT_TRUE(f.send_goal(1, path({{3, 0}})));
  const auto r = f.result_of(1);
  EXPECT_EQ(r.status(), kGoalAborted);
  EXPECT_EQ(r.result().error_code(), kFollowPathNoProgress);
  EXPECT_NE(r.result().error_msg().find("moved less than 0.5 m"), std::string::npos) << r.result().error_msg();
}
