// Nav2's controller interface of the dds transport: twist layouts, the path
// checks, the costmap inbox (no DDS), and over loopback DDS with this test
// as Nav2: the pose through TF (missing, static, stale), cmd_vel under a
// speed limit, paths in and refused, the transformed plan out.
#include <cmath>
#include <limits>

#include "costmap_inbox.hpp"
#include "dds_test_util.hpp"
#include "geometry_msgs/msg/TwistPubSubTypes.h"
#include "mppi/dds/twist.hpp"
#include "mppi/tf/tf_buffer.hpp"
#include "mppi/map_source.hpp"
#include "nav2_io.hpp"
#include "nav2_msgs/msg/CostmapPubSubTypes.h"
#include "nav2_msgs/msg/CostmapUpdatePubSubTypes.h"
#include "nav_msgs/msg/OccupancyGridPubSubTypes.h"
#include "nav2_msgs/msg/SpeedLimitPubSubTypes.h"
#include "nav_msgs/msg/PathPubSubTypes.h"
#include "tf2_msgs/msg/TFMessagePubSubTypes.h"

using namespace mppi_test;
using mppi::dds::QosSpec;

namespace {
constexpr double kPi = 3.14159265358979323846;

/// State [x y theta], controls [vx wz] bounded to [-0.5, 1] m/s and +-2 rad/s.
class PlanarDynamics : public mppi::Dynamics {
 public:
  PlanarDynamics() {
    for (const char* n : {"x", "y", "theta"}) xs_.elements.push_back({n, "", ""});
    us_.elements = {{"vx", "m/s", "body FLU"}, {"wz", "rad/s", "body FLU"}};
  }
  const mppi::VectorSpec& state_spec() const override { return xs_; }
  const mppi::VectorSpec& control_spec() const override { return us_; }
  void step(const mppi::BatchView<const float>&, const mppi::BatchView<const float>&, float,
            const mppi::BatchView<float>&) const override {}
  void control_bounds(float* lo, float* hi) const override {
    lo[0] = -0.5f; hi[0] = 1.0f;
    lo[1] = -2.0f; hi[1] = 2.0f;
  }
  void nominal_control(float* u) const override { u[0] = u[1] = 0.f; }
  bool state_from_odometry(const mppi::OdometryData& o, float* x, std::string*) const override {
    x[0] = static_cast<float>(o.position[0]);
    x[1] = static_cast<float>(o.position[1]);
    mppi::Pose p;
    p.orientation = o.orientation;
    x[2] = static_cast<float>(p.yaw());
    return true;
  }
  bool odometry_from_state(const float* x, mppi::OdometryData* o, std::string*) const override {
    o->position = {x[0], x[1], 0};
    o->orientation = mppi::Pose::from_yaw({0, 0, 0}, x[2]).orientation;
    return true;
  }

 private:
  mppi::VectorSpec xs_, us_;
};

mppi::VectorSpec controls(std::initializer_list<const char*> names) {
  mppi::VectorSpec s;
  for (const char* n : names) s.elements.push_back({n, "", ""});
  return s;
}

geometry_msgs::msg::dds_::PoseStamped_ pose_msg(double x, double y, double yaw, const std::string& frame = "",
                                               double stamp = 0) {
  geometry_msgs::msg::dds_::PoseStamped_ p;
  p.header().frame_id(frame);
  mppi::dds::to_wire(mppi::Stamp::from_seconds(stamp), &p.header().stamp());
  p.pose().position().x(x);
  p.pose().position().y(y);
  p.pose().orientation().z(std::sin(yaw / 2));
  p.pose().orientation().w(std::cos(yaw / 2));
  return p;
}

nav_msgs::msg::dds_::Path_ path_msg(const std::string& frame, std::vector<geometry_msgs::msg::dds_::PoseStamped_> poses) {
  nav_msgs::msg::dds_::Path_ p;
  p.header().frame_id(frame);
  p.poses() = std::move(poses);
  return p;
}

tf2_msgs::msg::dds_::TFMessage_ tf_msg(const std::string& parent, const std::string& child, double stamp, double x,
                                       double y, double yaw) {
  geometry_msgs::msg::dds_::TransformStamped_ ts;
  ts.header().frame_id(parent);
  mppi::dds::to_wire(mppi::Stamp::from_seconds(stamp), &ts.header().stamp());
  ts.child_frame_id(child);
  ts.transform().translation().x(x);
  ts.transform().translation().y(y);
  ts.transform().rotation().z(std::sin(yaw / 2));
  ts.transform().rotation().w(std::cos(yaw / 2));
  tf2_msgs::msg::dds_::TFMessage_ m;
  m.transforms().push_back(ts);
  return m;
}

nav_msgs::msg::dds_::Odometry_ odom_msg(double stamp, double x, double y, double yaw) {
  mppi::OdometryData o;
  o.stamp = mppi::Stamp::from_seconds(stamp);
  o.frame_id = "odom";
  o.child_frame_id = "base_link";
  o.position = {x, y, 0};
  o.orientation = mppi::Pose::from_yaw({0, 0, 0}, yaw).orientation;
  nav_msgs::msg::dds_::Odometry_ m;
  mppi::dds::to_wire(o, &m);
  return m;
}

double wall() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}
}  // namespace

TEST(DdsNav2, TwistLayoutsByControlName) {
  mppi::dds::TwistLayout l;
  std::string why;
  ASSERT_TRUE(l.from_spec(controls({"vx", "wz"}), &why)) << why;
  const float u[2] = {0.5f, -1.0f};
  auto t = l.to_twist(u);
  EXPECT_EQ(t[0], 0.5);
  EXPECT_EQ(t[5], -1.0);
  float back[2] = {0, 0};
  double dropped = -1;
  l.to_controls({0.25, 0.3, 0, 0, 0, 0.75}, back, &dropped);
  EXPECT_EQ(back[0], 0.25f);
  EXPECT_EQ(back[1], 0.75f);
  EXPECT_DOUBLE_EQ(dropped, 0.3);  // a diff drive cannot follow vy
  ASSERT_TRUE(l.from_spec(controls({"vx", "vy", "wz"}), &why)) << why;
  float omni[3];
  l.to_controls({0.25, 0.3, 0, 0, 0, 0.75}, omni, &dropped);
  EXPECT_EQ(omni[1], 0.3f);
  EXPECT_EQ(dropped, 0.0);
  // Ackermann with curvature: wz = vx * kappa.
  ASSERT_TRUE(l.from_spec(controls({"vx", "kappa"}), &why)) << why;
  const float a[2] = {2.0f, 0.5f};
  EXPECT_DOUBLE_EQ(l.to_twist(a)[5], 1.0);
  float ak[2];
  l.to_controls({2.0, 0, 0, 0, 0, 1.0}, ak, nullptr);
  EXPECT_EQ(ak[1], 0.5f);
  // Steering angle and wheel speeds have no twist form.
  EXPECT_FALSE(l.from_spec(controls({"vx", "steer"}), &why));
  EXPECT_NE(why.find("control 'steer' has no geometry_msgs/Twist form"), std::string::npos) << why;
  EXPECT_FALSE(l.from_spec(controls({"wl", "wr"}), &why));
}

TEST(DdsNav2, PathChecksAndTransform) {
  mppi::tf::TfBuffer tf;
  ASSERT_TRUE(tf.set_transform("map", "odom", 0, mppi::tf::Transform::planar(1, 2, kPi / 2), true, nullptr));
  std::vector<mppi::Pose> out;
  std::string why;
  // In map, brought into odom: map (1, 3) is odom (1, 0) (odom is at (1, 2) turned by 90 deg).
  auto ok = path_msg("map", {pose_msg(1, 2, kPi / 2), pose_msg(1, 3, kPi / 2)});
  ASSERT_TRUE(mppi::dds::path_in_frame(ok, &tf, "odom", 100, &out, &why)) << why;
  ASSERT_EQ(out.size(), 2u);
  EXPECT_NEAR(out[1].position[0], 1.0, 1e-9);
  EXPECT_NEAR(out[1].position[1], 0.0, 1e-9);
  EXPECT_NEAR(out[1].yaw(), 0.0, 1e-9);
  // Bad paths: a defined refusal each.
  EXPECT_FALSE(mppi::dds::path_in_frame(path_msg("map", {}), &tf, "odom", 100, &out, &why));
  EXPECT_NE(why.find("it is empty"), std::string::npos);
  EXPECT_FALSE(mppi::dds::path_in_frame(path_msg("earth", {pose_msg(0, 0, 0)}), &tf, "odom", 100, &out, &why));
  EXPECT_NE(why.find("frame 'earth' cannot be brought into 'odom'"), std::string::npos) << why;
  EXPECT_FALSE(mppi::dds::path_in_frame(ok, nullptr, "odom", 100, &out, &why));
  EXPECT_NE(why.find("tf is off"), std::string::npos) << why;
  auto nan = ok;
  nan.poses()[1].pose().position().y(std::numeric_limits<double>::quiet_NaN());
  EXPECT_FALSE(mppi::dds::path_in_frame(nan, &tf, "odom", 100, &out, &why));
  EXPECT_NE(why.find("pose 1 has a NaN"), std::string::npos) << why;
  auto back = path_msg("map", {pose_msg(0, 0, 0, "map", 5.0), pose_msg(1, 0, 0, "map", 4.0)});
  EXPECT_FALSE(mppi::dds::path_in_frame(back, &tf, "odom", 100, &out, &why));
  EXPECT_NE(why.find("pose stamps go back at pose 1"), std::string::npos) << why;
  // A pose in its own frame comes from there: pose 0 (map) is moved, pose 1 (odom) is not.
  auto mixed = path_msg("map", {pose_msg(1, 3, 0, "map"), pose_msg(4, 5, 0, "odom")});
  ASSERT_TRUE(mppi::dds::path_in_frame(mixed, &tf, "odom", 100, &out, &why)) << why;
  EXPECT_NEAR(out[0].position[0], 1.0, 1e-9);
  EXPECT_NEAR(out[0].position[1], 0.0, 1e-9);
  EXPECT_NEAR(out[0].yaw(), -kPi / 2, 1e-9);
  EXPECT_NEAR(out[1].position[0], 4.0, 1e-12);
  EXPECT_NEAR(out[1].position[1], 5.0, 1e-12);
  auto lost = path_msg("map", {pose_msg(0, 0, 0, "map"), pose_msg(1, 0, 0, "camera")});
  EXPECT_FALSE(mppi::dds::path_in_frame(lost, &tf, "odom", 100, &out, &why));
  EXPECT_NE(why.find("frame 'camera' cannot be brought into 'odom' (pose 1"), std::string::npos) << why;
  // A dynamic transform at the path's stamp, within transform_tolerance of its newest sample.
  ASSERT_TRUE(tf.set_transform("odom", "base_link", 20.0, mppi::tf::Transform::planar(0.5, 0, 0), false, nullptr));
  auto body = path_msg("base_link", {pose_msg(1, 0, 0)});
  mppi::dds::to_wire(mppi::Stamp::from_seconds(20.05), &body.header().stamp());
  ASSERT_TRUE(mppi::dds::path_in_frame(body, &tf, "odom", 100, &out, &why)) << why;
  EXPECT_NEAR(out[0].position[0], 1.5, 1e-12);
  mppi::dds::to_wire(mppi::Stamp::from_seconds(21.0), &body.header().stamp());
  EXPECT_FALSE(mppi::dds::path_in_frame(body, &tf, "odom", 100, &out, &why));
  EXPECT_NE(why.find("is stale"), std::string::npos) << why;
  EXPECT_FALSE(mppi::dds::path_in_frame(ok, &tf, "odom", 1, &out, &why));
  EXPECT_NE(why.find("more than max_path_poses 1"), std::string::npos) << why;
  // A zero quaternion is no rotation; the path's own frame needs no TF.
  auto zero = path_msg("odom", {pose_msg(3, 4, 0)});
  zero.poses()[0].pose().orientation().w(0.0);
  ASSERT_TRUE(mppi::dds::path_in_frame(zero, nullptr, "odom", 100, &out, &why)) << why;
  EXPECT_EQ(out[0].orientation[3], 1.0);
}

TEST(DdsNav2, CostmapInboxChecksAndWrites) {
  using mppi::maps::CostmapInbox;
  mppi::GridGeometry g;
  g.size = {10, 8, 1};
  g.resolution = {0.5, 0.5, 1};
  g.origin = {-2.0, -1.0, -0.5};
  CostmapInbox in;
  mppi::maps::CostmapInboxOptions o;
  o.frame = "odom";
  in.reset(g, o);
  mppi::VoxelGrid grid(g, mppi::Cell::kUnknown);
  // A 4 x 2 costmap at (-1, 0): grid cells x 2..5, y 2..3.
  std::vector<std::uint8_t> data = {0, 254, 253, 255, 100, 0, 0, 252};
  mppi::maps::ReceivedCostmap m;
  m.frame_id = "odom";
  m.resolution = 0.5f;
  m.size_x = 4;
  m.size_y = 2;
  m.origin_x = -1.0;
  m.origin_y = 0.0;
  m.data = data.data();
  m.data_size = data.size();
  std::string why;
  ASSERT_TRUE(in.accept(m, &why)) << why;
  EXPECT_EQ(in.apply(grid), 7u);  // the 255 cell stays unknown
  EXPECT_EQ(grid.at(2, 2, 0), mppi::Cell::kFree);
  EXPECT_EQ(grid.at(3, 2, 0), mppi::Cell::kOccupied);  // 254
  EXPECT_EQ(grid.at(4, 2, 0), mppi::Cell::kOccupied);  // 253 (inscribed) with lethal_cost 253
  EXPECT_EQ(grid.at(5, 2, 0), mppi::Cell::kUnknown);   // 255
  EXPECT_EQ(grid.at(2, 3, 0), mppi::Cell::kFree);      // 100
  EXPECT_EQ(grid.at(5, 3, 0), mppi::Cell::kFree);      // 252
  EXPECT_EQ(grid.at(1, 2, 0), mppi::Cell::kUnknown);   // not covered
  EXPECT_EQ(in.apply(grid), 0u);                       // nothing new
  // An update patches cell (1, 1) of the costmap: grid (3, 3).
  std::vector<std::uint8_t> one = {254};
  mppi::maps::ReceivedUpdate u;
  u.frame_id = "odom";
  u.x = 1;
  u.y = 1;
  u.size_x = 1;
  u.size_y = 1;
  u.data = one.data();
  u.data_size = 1;
  ASSERT_TRUE(in.accept(u, &why)) << why;
  EXPECT_EQ(in.apply(grid), 1u);
  EXPECT_EQ(grid.at(3, 3, 0), mppi::Cell::kOccupied);

  // Refusals, each counted by kind; nothing changes.
  auto bad = m;
  bad.data_size = 7;
  EXPECT_FALSE(in.accept(bad, &why));
  EXPECT_NE(why.find("size 4 x 2 does not match its 7 data bytes"), std::string::npos) << why;
  bad = m;
  bad.frame_id = "map";
  EXPECT_FALSE(in.accept(bad, &why));
  EXPECT_NE(why.find("frame 'map', expected 'odom'"), std::string::npos) << why;
  bad = m;
  bad.resolution = 0.05;
  EXPECT_FALSE(in.accept(bad, &why));
  bad = m;
  bad.origin_x = -0.8;
  EXPECT_FALSE(in.accept(bad, &why));
  EXPECT_NE(why.find("not on the grid's cell lattice"), std::string::npos) << why;
  bad = m;
  bad.origin_rotation = {0, 0, 0.38268343, 0.92387953};
  EXPECT_FALSE(in.accept(bad, &why));
  bad = m;
  bad.origin_y = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(in.accept(bad, &why));
  const std::vector<std::uint8_t> two = {0, 0};
  auto bu = u;
  bu.x = 3;
  bu.size_x = 2;
  bu.data = two.data();
  bu.data_size = 2;
  EXPECT_FALSE(in.accept(bu, &why));
  EXPECT_NE(why.find("outside the 4 x 2 costmap"), std::string::npos) << why;
  bu = u;
  bu.data_size = 0;
  EXPECT_FALSE(in.accept(bu, &why));
  EXPECT_EQ(in.refused(), 8u);
  EXPECT_EQ(in.refused_size(), 2u);
  EXPECT_EQ(in.refused_frame(), 1u);
  EXPECT_EQ(in.refused_geometry(), 5u);
  EXPECT_EQ(in.apply(grid), 0u);
  // An update before any full map is refused.
  CostmapInbox fresh;
  fresh.reset(g, o);
  EXPECT_FALSE(fresh.accept(u, &why));
  EXPECT_NE(why.find("no full costmap"), std::string::npos) << why;
  // OccupancyGrid values: -1 unknown, >= 99 occupied.
  std::vector<std::uint8_t> occ = {static_cast<std::uint8_t>(-1), 99, 98, 0};
  mppi::maps::ReceivedCostmap om = m;
  om.occupancy = true;
  om.size_x = 2;
  om.data = occ.data();
  om.data_size = occ.size();
  ASSERT_TRUE(fresh.accept(om, &why)) << why;
  mppi::VoxelGrid g2(g, mppi::Cell::kFree);
  fresh.apply(g2);
  EXPECT_EQ(g2.at(2, 2, 0), mppi::Cell::kUnknown);
  EXPECT_EQ(g2.at(3, 2, 0), mppi::Cell::kOccupied);
  EXPECT_EQ(g2.at(2, 3, 0), mppi::Cell::kFree);
}

// The transport with this test as Nav2: TF, odometry, speed limit and paths in; cmd_vel and the
// transformed plan out.
TEST(DdsNav2, PoseThroughTfSpeedLimitAndPathsOverDds) {
  const int domain = 83;
  PlanarDynamics dyn;
  CaptureLogger log;
  mppi::InitContext ctx;
  ctx.dynamics = &dyn;
  ctx.horizon = 5;
  ctx.logger = &log;
  auto t = make_dds({{"domain_id", domain},
                     {"command_type", std::string("twist")},
                     {"frame_id", std::string("odom")},
                     {"goal_topic", std::string("")},
                     {"tf", true},
                     {"global_frame", std::string("map")},
                     {"path_topic", std::string("plan")},
                     {"speed_limit_topic", std::string("speed_limit")},
                     {"transformed_plan_topic", std::string("transformed_global_plan")},
                     {"wait_for_state", 0.0}},
                    ctx);
  ASSERT_TRUE(t);
  auto peer = make_peer(domain, "nav2");
  ASSERT_TRUE(peer);
  std::string err;
  QosSpec tfq;
  tfq.depth = 100;
  auto* tf_w = peer->make_writer<tf2_msgs::msg::dds_::TFMessage_PubSubType>("/tf", tfq, &err);
  QosSpec latched = tfq;
  latched.transient_local = true;
  auto* tfs_w = peer->make_writer<tf2_msgs::msg::dds_::TFMessage_PubSubType>("/tf_static", latched, &err);
  auto* odom_w = peer->make_writer<nav_msgs::msg::dds_::Odometry_PubSubType>("odom", QosSpec{}, &err);
  auto* limit_w = peer->make_writer<nav2_msgs::msg::dds_::SpeedLimit_PubSubType>("speed_limit", QosSpec{}, &err);
  auto* plan_w = peer->make_writer<nav_msgs::msg::dds_::Path_PubSubType>("plan", QosSpec{}, &err);
  Collector<geometry_msgs::msg::dds_::Twist_> cmd;
  Collector<nav_msgs::msg::dds_::Path_> transformed;
  auto* cmd_r = peer->make_reader<geometry_msgs::msg::dds_::Twist_PubSubType>("cmd_vel", QosSpec{}, &cmd, &err);
  auto* plan_r = peer->make_reader<nav_msgs::msg::dds_::Path_PubSubType>("transformed_global_plan", QosSpec{},
                                                                         &transformed, &err);
  ASSERT_TRUE(tf_w && tfs_w && odom_w && limit_w && plan_w && cmd_r && plan_r) << err;
  ASSERT_TRUE(wait_until([&] {
    return matched_count(odom_w) > 0 && matched_count(tf_w) > 0 && matched_count(tfs_w) > 0 &&
           matched_count(limit_w) > 0 && matched_count(plan_w) > 0 && matched_count(cmd_r) > 0 &&
           matched_count(plan_r) > 0;
  }));
  const double t0 = std::floor(wall()) - 10.0;  // in the past: max_future (1 s) never refuses a stamp

  // 1. No map -> odom yet: the state is dropped with the transform named, nothing to command on.
  auto o1 = odom_msg(t0, 1.0, 0.0, 0.0);
  odom_w->write(&o1);
  ASSERT_TRUE(wait_until([&] { return metric(*t, "dds_dropped_tf") >= 1; }));
  EXPECT_FALSE(t->latest_state().x);
  EXPECT_TRUE(log.contains("no pose in 'map': frame 'map' is unknown")) << "see the log";

  // 2. A static map -> odom at (2, 1), turned 90 deg: odom (1, 0) is map (2, 2), yaw 90 deg.
  auto s = tf_msg("map", "odom", 0.0, 2.0, 1.0, kPi / 2);
  tfs_w->write(&s);
  ASSERT_TRUE(wait_until([&] { return metric(*t, "nav2_tf_received") >= 1; }));
  auto o2 = odom_msg(t0 + 0.1, 1.0, 0.0, 0.0);
  odom_w->write(&o2);
  ASSERT_TRUE(wait_until([&] { return metric(*t, "dds_odom_accepted") >= 1; }));
  mppi::StateSample st = t->latest_state();
  ASSERT_TRUE(st.x);
  EXPECT_NEAR(st.x[0], 2.0, 1e-5);
  EXPECT_NEAR(st.x[1], 2.0, 1e-5);
  EXPECT_NEAR(st.x[2], kPi / 2, 1e-5);

  // 3. A dynamic base_link -> laser does not matter; a dynamic map -> odom that is older than the
  // odometry by more than transform_tolerance (0.1 s) is stale: dropped again.
  auto d = tf_msg("map", "odom", t0 + 0.2, 2.0, 1.0, kPi / 2);
  tf_w->write(&d);
  ASSERT_TRUE(wait_until([&] { return metric(*t, "nav2_tf_received") >= 2; }));
  auto o3 = odom_msg(t0 + 1.0, 1.0, 0.0, 0.0);
  odom_w->write(&o3);
  ASSERT_TRUE(wait_until([&] { return metric(*t, "dds_dropped_tf") >= 2; }));
  EXPECT_TRUE(log.contains("map -> odom is stale")) << "see the log";
  EXPECT_EQ(metric(*t, "dds_odom_accepted"), 1.0);
  // A fresh one makes it good again.
  auto d2 = tf_msg("map", "odom", t0 + 1.0, 0.0, 0.0, 0.0);
  tf_w->write(&d2);
  ASSERT_TRUE(wait_until([&] { return metric(*t, "nav2_tf_received") >= 3; }));
  auto o4 = odom_msg(t0 + 1.05, 1.0, 0.5, 0.0);
  odom_w->write(&o4);
  ASSERT_TRUE(wait_until([&] { return metric(*t, "dds_odom_accepted") >= 2; }));
  st = t->latest_state();
  EXPECT_NEAR(st.x[0], 1.0, 1e-5);
  EXPECT_NEAR(st.x[1], 0.5, 1e-5);

  // 4. cmd_vel: a Twist (Jazzy) with vx, wz; a 50 % speed limit halves the bounds (1 m/s, 2 rad/s).
  const float u[2] = {0.9f, -1.5f};
  mppi::CommandOut c;
  c.u = u;
  c.time = t0 + 1.05;
  t->send_command(c);
  ASSERT_TRUE(wait_until([&] { return cmd.count.load() >= 1; }));
  EXPECT_NEAR(cmd.get().linear().x(), 0.9, 1e-6);
  EXPECT_NEAR(cmd.get().angular().z(), -1.5, 1e-6);
  nav2_msgs::msg::dds_::SpeedLimit_ lim;
  lim.percentage(true);
  lim.speed_limit(50.0);
  limit_w->write(&lim);
  ASSERT_TRUE(wait_until([&] { return metric(*t, "nav2_speed_limit_ratio") == 0.5; }));
  t->send_command(c);
  ASSERT_TRUE(wait_until([&] { return cmd.count.load() >= 2; }));
  EXPECT_NEAR(cmd.get().linear().x(), 0.5, 1e-6);
  EXPECT_NEAR(cmd.get().angular().z(), -1.0, 1e-6);
  EXPECT_EQ(metric(*t, "nav2_commands_limited"), 1.0);
  // The optimizer gets the limit in m/s (Transport::speed_limit(), the Reference's speed limit).
  EXPECT_DOUBLE_EQ(t->speed_limit(), 0.5);
  EXPECT_EQ(metric(*t, "nav2_speed_limit"), 0.5);
  // Absolute: 0.3 m/s of the 1 m/s bound; the command is clamped to it (and wz to 0.3 of its bound).
  lim.percentage(false);
  lim.speed_limit(0.3);
  limit_w->write(&lim);
  ASSERT_TRUE(wait_until([&] { return std::fabs(metric(*t, "nav2_speed_limit_ratio") - 0.3) < 1e-12; }));
  EXPECT_NEAR(t->speed_limit(), 0.3, 1e-12);
  t->send_command(c);
  ASSERT_TRUE(wait_until([&] { return cmd.count.load() >= 3; }));
  EXPECT_NEAR(cmd.get().linear().x(), 0.3, 1e-6);
  EXPECT_NEAR(cmd.get().angular().z(), -0.6, 1e-6);
  // 100 % (or more) is no limit: nothing lowers the Reference.
  lim.percentage(true);
  lim.speed_limit(100.0);
  limit_w->write(&lim);
  ASSERT_TRUE(wait_until([&] { return metric(*t, "nav2_speed_limit_ratio") == 1.0; }));
  EXPECT_EQ(t->speed_limit(), 0.0);
  lim.speed_limit(50.0);
  limit_w->write(&lim);
  ASSERT_TRUE(wait_until([&] { return metric(*t, "nav2_speed_limit_ratio") == 0.5; }));
  // Bad limits are refused and change nothing; 0 means no limit (Nav2).
  lim.speed_limit(std::numeric_limits<double>::quiet_NaN());
  limit_w->write(&lim);
  lim.speed_limit(-5);
  limit_w->write(&lim);
  ASSERT_TRUE(wait_until([&] { return metric(*t, "nav2_speed_limits_refused") >= 2; }));
  EXPECT_EQ(metric(*t, "nav2_speed_limit_ratio"), 0.5);
  lim.percentage(false);
  lim.speed_limit(0.0);
  limit_w->write(&lim);
  ASSERT_TRUE(wait_until([&] { return metric(*t, "nav2_speed_limit_ratio") == 1.0; }));
  EXPECT_EQ(t->speed_limit(), 0.0);

  // 5. Paths: bad ones refused with counters, a good one handed to the executive in map and
  // published back as the transformed plan.
  auto empty = path_msg("map", {});
  plan_w->write(&empty);
  auto unknown = path_msg("camera", {pose_msg(0, 0, 0)});
  plan_w->write(&unknown);
  auto nanp = path_msg("map", {pose_msg(std::numeric_limits<double>::quiet_NaN(), 0, 0)});
  plan_w->write(&nanp);
  ASSERT_TRUE(wait_until([&] { return metric(*t, "nav2_paths_refused") >= 3; }));
  std::vector<mppi::Pose> got;
  EXPECT_FALSE(t->poll_path(&got));
  // In odom (map -> odom is the identity at the latest time now): unchanged.
  auto good = path_msg("odom", {pose_msg(1, 0.5, 0), pose_msg(2, 0.5, 0), pose_msg(3, 1.0, 0.4)});
  plan_w->write(&good);
  ASSERT_TRUE(wait_until([&] { return transformed.count.load() >= 1; }));
  ASSERT_TRUE(t->poll_path(&got));
  ASSERT_EQ(got.size(), 3u);
  EXPECT_NEAR(got[2].position[0], 3.0, 1e-9);
  EXPECT_NEAR(got[2].yaw(), 0.4, 1e-9);
  EXPECT_EQ(transformed.get().header().frame_id(), "map");
  EXPECT_EQ(transformed.get().poses().size(), 3u);
  EXPECT_EQ(metric(*t, "nav2_paths_received"), 4.0);
  EXPECT_LT(log.longest(), 400u);  // one line each
  t->stop();
}

// The nav2_costmap map source over DDS: a costmap published before the source
// starts arrives (transient local, as Nav2 publishes it), an update patches
// it, a bad one is counted; the OccupancyGrid input likewise.
TEST(DdsNav2, CostmapSourceTakesNav2sLatchedCostmapAndUpdates) {
  const int domain = 86;
  auto peer = make_peer(domain, "local_costmap");
  ASSERT_TRUE(peer);
  std::string err;
  QosSpec latched;
  latched.depth = 1;
  latched.transient_local = true;
  auto* raw_w = peer->make_writer<nav2_msgs::msg::dds_::Costmap_PubSubType>("/local_costmap/costmap_raw", latched, &err);
  auto* upd_w = peer->make_writer<nav2_msgs::msg::dds_::CostmapUpdate_PubSubType>("/local_costmap/costmap_raw_updates",
                                                                                  latched, &err);
  auto* occ_w = peer->make_writer<nav_msgs::msg::dds_::OccupancyGrid_PubSubType>("/local_costmap/costmap", latched, &err);
  ASSERT_TRUE(raw_w && upd_w && occ_w) << err;
  // 4 x 2 cells of 0.5 m at (1, 1) in odom, published before the source exists.
  nav2_msgs::msg::dds_::Costmap_ c;
  c.header().frame_id("odom");
  c.metadata().resolution(0.5f);
  c.metadata().size_x(4);
  c.metadata().size_y(2);
  c.metadata().origin().position().x(1.0);
  c.metadata().origin().position().y(1.0);
  c.metadata().origin().orientation().w(1.0);
  c.data() = {0, 254, 0, 0, 0, 0, 0, 253};
  raw_w->write(&c);
  nav_msgs::msg::dds_::OccupancyGrid_ g;
  g.header().frame_id("odom");
  g.info().resolution(0.5f);
  g.info().width(2);
  g.info().height(1);
  g.info().origin() = c.metadata().origin();
  g.data() = {100, static_cast<std::uint8_t>(-1)};
  occ_w->write(&g);

  static mppi::Registry registry;
  auto make = [&](const Params& params) -> std::shared_ptr<mppi::MapSource> {
    auto m = registry.create_as<mppi::MapSource>("nav2_costmap", mppi::PluginKind::kMapSource, &err);
    EXPECT_TRUE(m) << err;
    if (!m) return nullptr;
    mppi::ParameterDeclarer d;
    m->declare_parameters(d);
    for (const auto& sp : d.specs()) sp->assign(sp->default_value);
    for (const auto& [k, v] : params) {
      const mppi::ParamSpec* sp = d.find(k);
      EXPECT_TRUE(sp) << k;
      if (sp) sp->assign(v);
    }
    mppi::InitContext ctx;
    EXPECT_TRUE(m->init(ctx, &err)) << err;
    return m;
  };
  const Params common = {{"domain_id", domain}, {"frame", std::string("odom")}, {"bounds", std::vector<double>{0, 0, 4, 3}},
                         {"resolution", 0.5}, {"wait_for_map", 10.0}};
  auto raw = make(common);
  ASSERT_TRUE(raw);
  mppi::VoxelGrid grid;
  raw->initialize(grid);  // waits for the latched costmap
  ASSERT_EQ(grid.nx(), 8);
  ASSERT_EQ(grid.ny(), 6);
  EXPECT_EQ(grid.at(3, 2, 0), mppi::Cell::kOccupied);  // (1.5..2, 1..1.5): the 254
  EXPECT_EQ(grid.at(2, 2, 0), mppi::Cell::kFree);
  EXPECT_EQ(grid.at(5, 3, 0), mppi::Cell::kOccupied);  // the 253
  EXPECT_EQ(grid.at(0, 0, 0), mppi::Cell::kUnknown);   // not covered
  EXPECT_EQ(grid.at(-1, 0, 0), mppi::Cell::kOccupied); // outside: occupied
  // An update: cell (0, 0) of the costmap becomes lethal; a bad one (size != data) is counted.
  nav2_msgs::msg::dds_::CostmapUpdate_ u;
  u.header().frame_id("odom");
  u.size_x(1);
  u.size_y(1);
  u.data() = {254};
  upd_w->write(&u);
  u.size_x(2);
  upd_w->write(&u);
  auto counted = [&](const std::string& key) {
    for (const auto& m : raw->metrics()) if (m.key == key) return m.value;
    return -1.0;
  };
  ASSERT_TRUE(wait_until([&] { return counted("costmap_refused_size") >= 1.0; }));
  mppi::MapUpdateInput in;
  raw->update(in, grid);
  EXPECT_EQ(grid.at(2, 2, 0), mppi::Cell::kOccupied);
  EXPECT_EQ(counted("costmap_accepted"), 2.0);

  Params occ = common;
  occ["input"] = std::string("occupancy_grid");
  occ["node_name"] = std::string("occupancy_client");
  auto og = make(occ);
  ASSERT_TRUE(og);
  mppi::VoxelGrid g2;
  og->initialize(g2);
  EXPECT_EQ(g2.at(2, 2, 0), mppi::Cell::kOccupied);  // 100
  EXPECT_EQ(g2.at(3, 2, 0), mppi::Cell::kUnknown);   // -1
}
