// Nav2's follow_path action (mppi/dds/ros2_follow_path.hpp on the generic
// action server) over Fast DDS on loopback, this test as Nav2's behaviour
// tree (an rclcpp_action client's calls, built from the official definitions
// with the service layer): rejection while the node may not command, invalid
// paths (empty, NaN, decreasing stamps, another frame) ending with Nav2's
// error codes, a goal that succeeds with get_result answered when it ends,
// feedback, preemption by a new goal, cancel (and cancel of unknown and ended
// goals), a robot that makes no progress, and paths in other frames brought
// into the controller's through the TF buffer (rotated and moving frames, a
// pose's own frame, a missing or stale transform: TF_ERROR). Domains 146, 148,
// 149, 160 (one per test: ctest runs the tests of this file as parallel
// processes).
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

void stamp(geometry_msgs::msg::dds_::PoseStamped_* ps, double t) { to_wire(mppi::Stamp::from_seconds(t), &ps->header().stamp()); }
void stamp(nav_msgs::msg::dds_::Path_* p, double t) { to_wire(mppi::Stamp::from_seconds(t), &p->header().stamp()); }
void set_yaw(geometry_msgs::msg::dds_::PoseStamped_* ps, double yaw) {
  ps->pose().orientation().z(std::sin(yaw / 2));
  ps->pose().orientation().w(std::cos(yaw / 2));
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

// The transform of a path into the controller's frame, against hand-computed
// numbers: odom sits at map (2, 1) turned by 90 degrees (static), and a moving
// frame `base` under map (dynamic samples at 10 s and 11 s).
TEST(Ros2FollowPath, PathsInOtherFramesComeThroughTf) {
  mppi::tf::TfBufferOptions to;
  to.tolerance = 0.1;
  mppi::tf::TfBuffer tf(to);
  ASSERT_TRUE(tf.set_transform("map", "odom", 0.0, mppi::tf::Transform::planar(2, 1, M_PI / 2), true, nullptr));
  ASSERT_TRUE(tf.set_transform("map", "base", 10.0, mppi::tf::Transform::planar(0, 0, 0), false, nullptr));
  ASSERT_TRUE(tf.set_transform("map", "base", 11.0, mppi::tf::Transform::planar(1, 0, 0), false, nullptr));
  std::vector<mppi::Pose> out;
  std::uint16_t code = 0;
  std::string why;
  // odom (1, 0) heading 0.3 is map (2, 2) heading 0.3 + 90 deg; odom (0, 2) is map (0, 1).
  auto p = path({{1, 0}, {0, 2}}, "odom");
  set_yaw(&p.poses()[0], 0.3);
  ASSERT_TRUE(follow_path_check(p, "map", &out, &code, &why, &tf)) << why;
  ASSERT_EQ(out.size(), 2u);
  EXPECT_NEAR(out[0].position[0], 2.0, 1e-12);
  EXPECT_NEAR(out[0].position[1], 2.0, 1e-12);
  EXPECT_NEAR(out[0].yaw(), 0.3 + M_PI / 2, 1e-12);
  EXPECT_NEAR(out[1].position[0], 0.0, 1e-12);
  EXPECT_NEAR(out[1].position[1], 1.0, 1e-12);
  EXPECT_NEAR(out[1].yaw(), M_PI / 2, 1e-12);
  // And back: map (2, 2) is odom (1, 0).
  auto back = path({{2, 2}}, "map");
  ASSERT_TRUE(follow_path_check(back, "odom", &out, &code, &why, &tf)) << why;
  EXPECT_NEAR(out[0].position[0], 1.0, 1e-12);
  EXPECT_NEAR(out[0].position[1], 0.0, 1e-12);
  EXPECT_NEAR(out[0].yaw(), -M_PI / 2, 1e-12);
  // A pose's own frame wins over the path's: pose 1 in odom, the rest in map.
  auto mixed = path({{5, 5}, {1, 0}}, "map");
  mixed.poses()[1].header().frame_id("odom");
  ASSERT_TRUE(follow_path_check(mixed, "map", &out, &code, &why, &tf)) << why;
  EXPECT_NEAR(out[0].position[0], 5.0, 1e-12);
  EXPECT_NEAR(out[1].position[0], 2.0, 1e-12);
  EXPECT_NEAR(out[1].position[1], 2.0, 1e-12);
  // A moving frame at the path's stamp: halfway between its samples (x 0.5), at each pose's own
  // stamp when it has one (11 s: x 1), at the latest time when nothing is stamped (x 1).
  auto moving = path({{0, 1}, {0, 2}}, "base");
  stamp(&moving, 10.5);
  ASSERT_TRUE(follow_path_check(moving, "map", &out, &code, &why, &tf)) << why;
  EXPECT_NEAR(out[0].position[0], 0.5, 1e-12);
  EXPECT_NEAR(out[0].position[1], 1.0, 1e-12);
  stamp(&moving.poses()[1], 11.0);
  ASSERT_TRUE(follow_path_check(moving, "map", &out, &code, &why, &tf)) << why;
  EXPECT_NEAR(out[0].position[0], 0.5, 1e-12);
  EXPECT_NEAR(out[1].position[0], 1.0, 1e-12);
  auto unstamped = path({{0, 1}}, "base");
  ASSERT_TRUE(follow_path_check(unstamped, "map", &out, &code, &why, &tf)) << why;
  EXPECT_NEAR(out[0].position[0], 1.0, 1e-12);
  // Within the tolerance (0.1 s) after the newest sample: that sample; beyond it: stale, TF_ERROR.
  stamp(&unstamped, 11.1);
  ASSERT_TRUE(follow_path_check(unstamped, "map", &out, &code, &why, &tf)) << why;
  EXPECT_NEAR(out[0].position[0], 1.0, 1e-12);
  stamp(&unstamped, 11.5);
  EXPECT_FALSE(follow_path_check(unstamped, "map", &out, &code, &why, &tf));
  EXPECT_EQ(code, kFollowPathTfError);
  EXPECT_NE(why.find("frame 'base' cannot be brought into 'map'"), std::string::npos) << why;
  EXPECT_NE(why.find("stale"), std::string::npos) << why;
  EXPECT_EQ(why.find('\n'), std::string::npos) << "one line";
  EXPECT_TRUE(out.empty()) << "nothing handed on";
  // Before the buffer's oldest sample: refused too.
  stamp(&unstamped, 5.0);
  EXPECT_FALSE(follow_path_check(unstamped, "map", &out, &code, &why, &tf));
  EXPECT_EQ(code, kFollowPathTfError);
  // No transform at all: an unknown frame, a frame not connected, no buffer.
  EXPECT_FALSE(follow_path_check(path({{1, 0}}, "camera"), "map", &out, &code, &why, &tf));
  EXPECT_EQ(code, kFollowPathTfError);
  EXPECT_NE(why.find("'camera' cannot be brought into 'map'"), std::string::npos) << why;
  EXPECT_NE(why.find("unknown"), std::string::npos) << why;
  ASSERT_TRUE(tf.set_transform("earth", "moon", 0.0, mppi::tf::Transform::identity(), true, nullptr));
  EXPECT_FALSE(follow_path_check(path({{1, 0}}, "moon"), "map", &out, &code, &why, &tf));
  EXPECT_EQ(code, kFollowPathTfError);
  EXPECT_NE(why.find("not connected"), std::string::npos) << why;
  EXPECT_FALSE(follow_path_check(p, "map", &out, &code, &why, nullptr));
  EXPECT_EQ(code, kFollowPathTfError);
  EXPECT_NE(why.find("tf is off"), std::string::npos) << why;
  // The path's checks come first: a NaN pose in another frame is INVALID_PATH.
  auto nan = p;
  nan.poses()[1].pose().position().x(std::nan(""));
  EXPECT_FALSE(follow_path_check(nan, "map", &out, &code, &why, &tf));
  EXPECT_EQ(code, kFollowPathInvalidPath);
}

// Over DDS: the server with the node's TF buffer takes a path in odom and
// hands it on in map; a path in a frame TF does not know and a stale one end
// with TF_ERROR naming both frames, and reach nothing.
TEST(Ros2FollowPath, ServerTransformsGoalPathsThroughTheBuffer) {
  mppi::tf::TfBufferOptions to;
  to.tolerance = 0.1;
  mppi::tf::TfBuffer tf(to);
  ASSERT_TRUE(tf.set_transform("map", "odom", 0.0, mppi::tf::Transform::planar(2, 1, M_PI / 2), true, nullptr));
  ASSERT_TRUE(tf.set_transform("odom", "base_link", 50.0, mppi::tf::Transform::planar(0, 0, 0), false, nullptr));
  auto o = options();
  o.tf = &tf;
  Fixture f(160, o);
  f.may_command = true;
  f.fp->update_pose(1.0, {0, 0, 0});
  ASSERT_TRUE(f.send_goal(1, path({{1, 0}, {3, 0}}, "odom")));
  ASSERT_TRUE(wait_until([&] { return f.fp->executing(); }));
  {
    std::lock_guard<std::mutex> lk(f.mu);
    ASSERT_EQ(f.handed.size(), 1u);
    ASSERT_EQ(f.handed[0].size(), 2u);
    EXPECT_NEAR(f.handed[0][0].position[0], 2.0, 1e-12);
    EXPECT_NEAR(f.handed[0][0].position[1], 2.0, 1e-12);
    EXPECT_NEAR(f.handed[0][1].position[0], 2.0, 1e-12);
    EXPECT_NEAR(f.handed[0][1].position[1], 4.0, 1e-12);
    EXPECT_NEAR(f.handed[0][1].yaw(), M_PI / 2, 1e-12);
  }
  // Feedback measures to the path's end in map: the robot at map (0, 0) is sqrt(20) m from (2, 4).
  ASSERT_TRUE(wait_until([&] {
    return f.feedback.count.load() > 0 &&
           std::fabs(f.feedback.get().feedback().distance_to_goal() - static_cast<float>(std::sqrt(20.0))) < 1e-5f;
  }));
  ASSERT_TRUE(f.send_goal(2, path({{1, 0}}, "camera")));
  auto r = f.result_of(2);
  EXPECT_EQ(r.status(), kGoalAborted);
  EXPECT_EQ(r.result().error_code(), kFollowPathTfError);
  EXPECT_NE(r.result().error_msg().find("'camera' cannot be brought into 'map'"), std::string::npos)
      << r.result().error_msg();
  auto stale = path({{1, 0}}, "base_link");
  stamp(&stale, 51.0);  // base_link's newest sample is 1 s older
  ASSERT_TRUE(f.send_goal(3, stale));
  r = f.result_of(3);
  EXPECT_EQ(r.result().error_code(), kFollowPathTfError);
  EXPECT_NE(r.result().error_msg().find("stale"), std::string::npos) << r.result().error_msg();
  EXPECT_EQ(f.fp->goals_invalid(), 2u);
  std::lock_guard<std::mutex> lk(f.mu);
  EXPECT_EQ(f.handed.size(), 1u) << "no path without its transform reaches the controller";
}
