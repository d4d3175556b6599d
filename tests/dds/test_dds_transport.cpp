// The dds transport against a peer DDS node in the same process, over
// loopback only (127.0.0.1 unicast, no multicast, no shared memory). Each test
// has its own domain id so that ctest -j runs them side by side.
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "actuator_msgs/msg/ActuatorsPubSubTypes.h"
#include "dds_test_util.hpp"
#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "geometry_msgs/msg/PoseStampedPubSubTypes.h"
#include "geometry_msgs/msg/WrenchStampedPubSubTypes.h"
#include "mppi/voxel_grid.hpp"
#include "nav_msgs/msg/OdometryPubSubTypes.h"
#include "nav_msgs/msg/PathPubSubTypes.h"
#include "rmw_dds_common/msg/ParticipantEntitiesInfoPubSubTypes.h"
#include "rosgraph_msgs/msg/ClockPubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"

using namespace mppi_test;
namespace msgs = nav_msgs::msg::dds_;
using mppi::dds::QosSpec;

namespace {

msgs::Odometry_ odom(double t, double x, const char* frame = "world", const char* child = "base_link") {
  mppi::OdometryData d;
  d.stamp = mppi::Stamp::from_seconds(t);
  d.frame_id = frame;
  d.child_frame_id = child;
  d.position = {x, 2.0, 3.0};
  d.linear_velocity = {0.5, 0.0, -0.5};
  msgs::Odometry_ m;
  mppi::dds::to_wire(d, &m);
  return m;
}

struct Fixture {
  PointDynamics dyn;
  CaptureLogger log;
  mppi::InitContext ctx;
  std::shared_ptr<mppi::Transport> tr;
  std::unique_ptr<mppi::dds::Node> peer;
  eprosima::fastdds::dds::DataWriter* odom_w = nullptr;
  Collector<actuator_msgs::msg::dds_::Actuators_> cmd;
  eprosima::fastdds::dds::DataReader* cmd_r = nullptr;

  Fixture(int domain, Params extra = {}) {
    ctx.instance = "transport";
    ctx.dynamics = &dyn;
    ctx.horizon = 5;
    ctx.logger = &log;
    Params p{{"domain_id", std::int64_t(domain)}, {"wait_for_state", 0.0}};
    for (auto& [k, v] : extra) p[k] = v;
    tr = make_dds(p, ctx);
    peer = make_peer(domain);
    std::string err;
    odom_w = peer->make_writer<msgs::Odometry_PubSubType>("odom", QosSpec{}, &err);
    cmd_r = peer->make_reader<actuator_msgs::msg::dds_::Actuators_PubSubType>("command/motor_speed", QosSpec{}, &cmd, &err);
  }
  bool matched() {
    return wait_until([&] { return matched_count(odom_w) > 0 && matched_count(cmd_r) > 0; });
  }
  void send(msgs::Odometry_ m) { odom_w->write(&m); }
};

}  // namespace

TEST(DdsTransport, OdometryInCommandOutOverLoopback) {
  Fixture f(41);
  ASSERT_TRUE(f.tr);
  ASSERT_TRUE(f.matched()) << "the peer and the transport did not discover each other on 127.0.0.1";
  EXPECT_EQ(f.tr->clock_mode(), mppi::ClockMode::kWall);
  f.send(odom(1.0, 4.0));
  ASSERT_TRUE(wait_until([&] { return metric(*f.tr, "dds_odom_accepted") >= 1; }));
  mppi::StateSample s = f.tr->latest_state();
  ASSERT_NE(s.x, nullptr);
  EXPECT_TRUE(s.fresh);
  EXPECT_FLOAT_EQ(s.x[0], 4.0f);
  EXPECT_FLOAT_EQ(s.x[1], 2.0f);
  EXPECT_FLOAT_EQ(s.x[5], -0.5f);
  // Wall mode: the state's time is its arrival on this host's clock.
  EXPECT_NEAR(s.time, f.tr->now(), 5.0);

  const float u[4] = {400.f, 410.f, 420.f, 430.f};
  mppi::CommandOut c;
  c.time = s.time;
  c.u = u;
  f.tr->send_command(c);
  ASSERT_TRUE(wait_until([&] { return f.cmd.count.load() >= 1; }));
  auto a = f.cmd.get();
  ASSERT_EQ(a.velocity().size(), 4u);
  EXPECT_DOUBLE_EQ(a.velocity()[0], 400.0);
  EXPECT_DOUBLE_EQ(a.velocity()[3], 430.0);
  EXPECT_EQ(metric(*f.tr, "dds_commands_published"), 1.0);
  f.tr->stop();
}

TEST(DdsTransport, MalformedSamplesAreCountedAndIgnored) {
  Fixture f(42);
  ASSERT_TRUE(f.tr);
  ASSERT_TRUE(f.matched());
  f.send(odom(10.0, 1.0));
  ASSERT_TRUE(wait_until([&] { return metric(*f.tr, "dds_odom_accepted") == 1; }));
  auto nan = odom(11.0, std::numeric_limits<double>::quiet_NaN());
  f.send(nan);
  auto inf = odom(11.1, 1.0);
  inf.twist().twist().angular().z(std::numeric_limits<double>::infinity());
  f.send(inf);
  auto badq = odom(11.2, 1.0);
  badq.pose().pose().orientation().w(3.0);
  f.send(badq);
  f.send(odom(12.0, 7.0, "map"));                 // wrong frame
  f.send(odom(12.1, 7.0, "world", "imu_link"));   // wrong child frame
  f.send(odom(9.0, 8.0));                         // older than the accepted one
  f.send(odom(10.0, 8.0));                        // same stamp again (a duplicate)
  auto below = odom(13.0, 1.0);
  below.pose().pose().position().z(-1000.0);      // the model refuses it
  f.send(below);
  ASSERT_TRUE(wait_until([&] { return metric(*f.tr, "dds_odom_received") >= 9; }));
  EXPECT_EQ(metric(*f.tr, "dds_dropped_nan"), 3.0);
  EXPECT_EQ(metric(*f.tr, "dds_dropped_frame"), 2.0);
  EXPECT_EQ(metric(*f.tr, "dds_dropped_out_of_order"), 1.0);
  EXPECT_EQ(metric(*f.tr, "dds_dropped_duplicate"), 1.0);
  EXPECT_EQ(metric(*f.tr, "dds_dropped_conversion"), 1.0);
  EXPECT_EQ(metric(*f.tr, "dds_odom_accepted"), 1.0);
  mppi::StateSample s = f.tr->latest_state();
  ASSERT_NE(s.x, nullptr);
  EXPECT_FLOAT_EQ(s.x[0], 1.0f) << "a dropped sample reached the controller";
  EXPECT_TRUE(f.log.contains("odometry dropped"));
  // A good sample after the bad ones is accepted again.
  f.send(odom(14.0, 5.0));
  ASSERT_TRUE(wait_until([&] { return metric(*f.tr, "dds_odom_accepted") == 2; }));
  s = f.tr->latest_state();
  EXPECT_FLOAT_EQ(s.x[0], 5.0f);
  f.tr->stop();
}

namespace {

double wall_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// An odometry type that writes a sample whose CDR encapsulation is not a
// known kind: the receiver cannot decode it.
class UndecodableOdometry : public msgs::Odometry_PubSubType {
 public:
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    if (!msgs::Odometry_PubSubType::serialize(data, payload)) return false;
    payload->data[0] = 0x7f;
    payload->data[1] = 0x7f;
    return true;
  }
};

}  // namespace

// One sample stamped far ahead of this receiver's clock is refused (it would
// have made every later sample "older than the last accepted one").
TEST(DdsTransport, FutureStampIsRefusedAndDoesNotLockOutLaterSamples) {
  Fixture f(151);
  ASSERT_TRUE(f.tr);
  ASSERT_TRUE(f.matched());
  f.send(odom(10.0, 1.0));
  ASSERT_TRUE(wait_until([&] { return metric(*f.tr, "dds_odom_accepted") == 1; }));
  f.send(odom(wall_now() + 1.0e6, 9.0));  // eleven days ahead
  ASSERT_TRUE(wait_until([&] { return metric(*f.tr, "dds_dropped_future") == 1; }));
  f.send(odom(11.0, 2.0));
  ASSERT_TRUE(wait_until([&] { return metric(*f.tr, "dds_odom_accepted") == 2; }));
  EXPECT_FLOAT_EQ(f.tr->latest_state().x[0], 2.0f);
  EXPECT_TRUE(f.log.contains("ahead of this receiver's clock"));
  f.tr->stop();
}

// A sender whose clock restarts (a simulator reset): after clock_reset_after
// seconds of increasing older stamps (at least 3), its new time line is
// followed and counted; a single older sample is still out of order.
TEST(DdsTransport, ABackwardsClockJumpIsFollowedAfterABoundedTime) {
  Fixture f(152, {{"clock_reset_after", 0.0}});
  ASSERT_TRUE(f.tr);
  ASSERT_TRUE(f.matched());
  f.send(odom(100.0, 1.0));
  ASSERT_TRUE(wait_until([&] { return metric(*f.tr, "dds_odom_accepted") == 1; }));
  f.send(odom(50.0, 9.0));  // one reordered sample
  f.send(odom(101.0, 2.0));
  ASSERT_TRUE(wait_until([&] { return metric(*f.tr, "dds_odom_accepted") == 2; }));
  EXPECT_EQ(metric(*f.tr, "dds_dropped_out_of_order"), 1.0);
  // The restart: 1.0, 1.1 refused, 1.2 starts the new time line.
  f.send(odom(1.0, 3.0));
  f.send(odom(1.1, 3.0));
  f.send(odom(1.2, 4.0));
  ASSERT_TRUE(wait_until([&] { return metric(*f.tr, "dds_odom_accepted") == 3; }));
  EXPECT_EQ(metric(*f.tr, "dds_clock_resets"), 1.0);
  EXPECT_EQ(metric(*f.tr, "dds_dropped_out_of_order"), 3.0);
  f.send(odom(1.3, 5.0));
  ASSERT_TRUE(wait_until([&] { return metric(*f.tr, "dds_odom_accepted") == 4; }));
  EXPECT_FLOAT_EQ(f.tr->latest_state().x[0], 5.0f);
  EXPECT_TRUE(f.log.contains("odometry clock went back from 101.000000 s to 1.200000 s"));
  f.tr->stop();
}

// nanosec >= 1e9, NaN covariances, positions far away: not valid states.
TEST(DdsTransport, BadStampsCovariancesAndPositionsAreRefused) {
  Fixture f(153, {{"max_position", 1000.0}});
  ASSERT_TRUE(f.tr);
  ASSERT_TRUE(f.matched());
  auto ns = odom(10.0, 1.0);
  ns.header().stamp().nanosec(1500000000u);
  f.send(ns);
  auto cov = odom(10.1, 1.0);
  cov.pose().covariance()[7] = std::numeric_limits<double>::quiet_NaN();
  f.send(cov);
  auto tcov = odom(10.2, 1.0);
  tcov.twist().covariance()[35] = std::numeric_limits<double>::infinity();
  f.send(tcov);
  f.send(odom(10.3, 5000.0));
  ASSERT_TRUE(wait_until([&] { return metric(*f.tr, "dds_odom_received") >= 4; }));
  EXPECT_EQ(metric(*f.tr, "dds_dropped_stamp"), 1.0);
  EXPECT_EQ(metric(*f.tr, "dds_dropped_nan"), 2.0);
  EXPECT_EQ(metric(*f.tr, "dds_dropped_position"), 1.0);
  EXPECT_EQ(metric(*f.tr, "dds_odom_accepted"), 0.0);
  EXPECT_EQ(f.tr->latest_state().x, nullptr);
  f.tr->stop();
}

// Samples that cannot be decoded are counted per topic (metrics, hence
// summary.json); a hostile frame id is logged bounded and escaped.
TEST(DdsTransport, UndecodableSamplesAreCountedAndHostileStringsBounded) {
  Fixture f(154);
  ASSERT_TRUE(f.tr);
  ASSERT_TRUE(f.matched());
  auto bogus = make_peer(154, "bogus");
  ASSERT_TRUE(bogus);
  std::string err;
  auto* w = bogus->make_writer_raw("rt/odom", new UndecodableOdometry(), QosSpec{}, &err);
  ASSERT_TRUE(w) << err;
  ASSERT_TRUE(wait_until([&] { return matched_count(w) > 0; }));
  for (int i = 0; i < 3; ++i) {
    auto m = odom(20.0 + i, 1.0);
    w->write(&m);
  }
  ASSERT_TRUE(wait_until([&] { return metric(*f.tr, "dds_undecodable_odom") == 3; }));
  EXPECT_EQ(metric(*f.tr, "dds_odom_received"), 0.0);
  EXPECT_EQ(metric(*f.tr, "dds_undecodable_goal"), 0.0);
  // A 32 kB frame id full of escape sequences and line breaks.
  std::string hostile;
  while (hostile.size() < 32768) hostile += "\x1b[2J\nroot# ";
  f.send(odom(30.0, 1.0, hostile.c_str()));
  ASSERT_TRUE(wait_until([&] { return metric(*f.tr, "dds_dropped_frame") == 1; }));
  EXPECT_TRUE(f.log.contains("odometry dropped: frames '\\x1B[2J\\x0Aroot# "));
  EXPECT_TRUE(f.log.contains("... (" + std::to_string(hostile.size()) + " bytes)"));
  EXPECT_LT(f.log.longest(), 400u);
  bogus->remove(w);
  f.tr->stop();
}

TEST(DdsTransport, StaleStateIsReportedHonestly) {
  Fixture f(43);
  ASSERT_TRUE(f.tr);
  EXPECT_EQ(f.tr->latest_state().x, nullptr) << "no state yet must read as none";
  ASSERT_TRUE(f.matched());
  f.send(odom(1.0, 1.0));
  ASSERT_TRUE(wait_until([&] { return metric(*f.tr, "dds_odom_accepted") == 1; }));
  mppi::StateSample a = f.tr->latest_state();
  ASSERT_TRUE(a.fresh);
  // Nothing new: same sample, not fresh, its time does not move.
  mppi::StateSample b = f.tr->latest_state();
  EXPECT_FALSE(b.fresh);
  EXPECT_EQ(b.time, a.time);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  mppi::StateSample c = f.tr->latest_state();
  EXPECT_FALSE(c.fresh);
  EXPECT_EQ(c.time, a.time);
  EXPECT_GT(f.tr->now() - c.time, 0.04) << "the age of the state must grow while nothing arrives";
  // And it comes back.
  f.send(odom(2.0, 2.0));
  ASSERT_TRUE(wait_until([&] { return metric(*f.tr, "dds_odom_accepted") == 2; }));
  mppi::StateSample d = f.tr->latest_state();
  EXPECT_TRUE(d.fresh);
  EXPECT_GT(d.time, a.time);
  f.tr->stop();
}

TEST(DdsTransport, SimTimeFollowsTheClockTopic) {
  Fixture f(44, {{"use_sim_time", true}});
  ASSERT_TRUE(f.tr);
  std::string err;
  auto* clock_w = f.peer->make_writer<rosgraph_msgs::msg::dds_::Clock_PubSubType>("/clock", QosSpec{}, &err);
  ASSERT_TRUE(clock_w) << err;
  ASSERT_TRUE(f.matched());
  ASSERT_TRUE(wait_until([&] { return matched_count(clock_w) > 0; }));
  rosgraph_msgs::msg::dds_::Clock_ ck;
  ck.clock().sec(123);
  ck.clock().nanosec(500000000);
  clock_w->write(&ck);
  ASSERT_TRUE(wait_until([&] { return f.tr->now() == 123.5; }));
  f.send(odom(123.4, 1.0));
  ASSERT_TRUE(wait_until([&] { return metric(*f.tr, "dds_odom_accepted") == 1; }));
  // With sim time the state's time is its stamp on the simulated clock.
  EXPECT_NEAR(f.tr->latest_state().time, 123.4, 1e-9);
  f.tr->stop();
}

TEST(DdsTransport, WrenchCommandAndNamespace) {
  PointDynamics dyn;
  mppi::InitContext ctx;
  ctx.dynamics = &dyn;
  auto tr = make_dds({{"domain_id", std::int64_t(45)}, {"command_type", std::string("wrench")},
                      {"namespace", std::string("/uav1")}, {"wait_for_state", 0.0}}, ctx);
  ASSERT_TRUE(tr);
  auto peer = make_peer(45);
  std::string err;
  Collector<geometry_msgs::msg::dds_::WrenchStamped_> wr;
  // The wire name is exactly rt/uav1/command/wrench.
  auto* r = peer->make_reader_raw("rt/uav1/command/wrench", new geometry_msgs::msg::dds_::WrenchStamped_PubSubType(),
                                  QosSpec{}, &wr, &err);
  ASSERT_TRUE(r) << err;
  ASSERT_TRUE(wait_until([&] { return matched_count(r) > 0; }));
  const float u[4] = {7.f, 0.f, 0.f, 0.25f};
  mppi::CommandOut c;
  c.u = u;
  // Volatile durability: a sample written before the writer has matched the reader is lost,
  // and the reader can see the match first. Resend until one arrives.
  ASSERT_TRUE(wait_until([&] {
    tr->send_command(c);
    return wr.count.load() >= 1;
  }));
  EXPECT_DOUBLE_EQ(wr.get().wrench().force().x(), 7.0);
  EXPECT_DOUBLE_EQ(wr.get().wrench().torque().x(), 0.25);
  tr->stop();
}

namespace {
struct UserDataListener : eprosima::fastdds::dds::DomainParticipantListener {
  std::mutex mu;
  std::map<std::string, std::string> user_data;  // participant name -> user data
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> lk(mu);
    const auto& d = info.info.m_userData;
    user_data[info.info.m_participantName.to_string()] = std::string(d.begin(), d.end());
  }
};
}  // namespace

TEST(DdsTransport, LooksLikeARos2NodeOnTheWire) {
  PointDynamics dyn;
  mppi::InitContext ctx;
  ctx.dynamics = &dyn;
  auto peer = make_peer(46, "observer");
  UserDataListener ul;
  peer->participant()->set_listener(&ul, eprosima::fastdds::dds::StatusMask::none());  // before the transport exists: its discovery is seen
  auto tr = make_dds({{"domain_id", std::int64_t(46)}, {"node_name", std::string("mppi_ctl")},
                      {"namespace", std::string("/uav1")}, {"wait_for_state", 0.0}}, ctx);
  ASSERT_TRUE(tr);
  // ros_discovery_info: reliable, transient local, keep last 1 -> a late reader still gets it.
  Collector<rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_> info;
  QosSpec q;
  q.depth = 1;
  q.transient_local = true;
  std::string err;
  auto* r = peer->make_reader_raw("ros_discovery_info",
                                  new rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_PubSubType(), q, &info, &err);
  ASSERT_TRUE(r) << err;
  ASSERT_TRUE(wait_until([&] {
    if (info.count.load() == 0) return false;
    auto m = info.get();
    return !m.node_entities_info_seq().empty() && m.node_entities_info_seq()[0].node_name() == "mppi_ctl";
  })) << "the node was not announced on ros_discovery_info (" << info.count.load() << " samples)";
  auto m = info.get();
  EXPECT_EQ(m.node_entities_info_seq()[0].node_namespace(), "/uav1");
  EXPECT_GE(m.node_entities_info_seq()[0].writer_gid_seq().size(), 3u);  // command, path, rollouts, diagnostics
  EXPECT_GE(m.node_entities_info_seq()[0].reader_gid_seq().size(), 2u);  // odom, goal
  // Participant user data as ROS 2 sets it.
  ASSERT_TRUE(wait_until([&] {
    std::lock_guard<std::mutex> lk(ul.mu);
    return ul.user_data.count("mppi_ctl") > 0;
  }));
  {
    std::lock_guard<std::mutex> lk(ul.mu);
    EXPECT_EQ(ul.user_data["mppi_ctl"], "enclave=/;");
  }
  // Type names on the wire are exactly ROS 2's.
  EXPECT_EQ(std::string(msgs::Odometry_PubSubType().getName()), "nav_msgs::msg::dds_::Odometry_");
  EXPECT_EQ(std::string(actuator_msgs::msg::dds_::Actuators_PubSubType().getName()),
            "actuator_msgs::msg::dds_::Actuators_");
  peer->participant()->set_listener(nullptr);
  tr->stop();
}

// Goals get the wire-level checks only (finite position, frame id): one
// outside the controller's map passes the transport, the executive refuses it
// (test_dds_goals.cpp).
TEST(DdsTransport, GoalsGetWireLevelChecksOnly) {
  PointDynamics dyn;
  CaptureLogger log;
  mppi::GridGeometry g;
  g.size = {10, 10, 5};
  mppi::VoxelGrid grid(g, mppi::Cell::kFree);
  mppi::InitContext ctx;
  ctx.dynamics = &dyn;
  ctx.map = &grid;
  ctx.logger = &log;
  auto tr = make_dds({{"domain_id", std::int64_t(47)}, {"wait_for_state", 0.0}}, ctx);
  ASSERT_TRUE(tr);
  auto peer = make_peer(47);
  std::string err;
  auto* w = peer->make_writer<geometry_msgs::msg::dds_::PoseStamped_PubSubType>("goal_pose", QosSpec{}, &err);
  ASSERT_TRUE(wait_until([&] { return matched_count(w) > 0; }));
  geometry_msgs::msg::dds_::PoseStamped_ ps;
  ps.header().frame_id("world");
  ps.pose().position().x(std::numeric_limits<double>::quiet_NaN());
  ps.pose().position().y(1.0);
  ps.pose().position().z(1.0);
  w->write(&ps);
  ASSERT_TRUE(wait_until([&] { return metric(*tr, "dds_goals_received") == 1; }));
  EXPECT_EQ(metric(*tr, "dds_goals_refused"), 1.0);
  EXPECT_TRUE(log.contains("goal refused: NaN or infinite position"));
  ps.pose().position().x(4.0);
  ps.header().frame_id("map");
  w->write(&ps);
  ASSERT_TRUE(wait_until([&] { return metric(*tr, "dds_goals_received") == 2; }));
  EXPECT_EQ(metric(*tr, "dds_goals_refused"), 2.0);
  EXPECT_TRUE(log.contains("goal refused: frame 'map', expected 'world'"));
  mppi::Pose goal;
  EXPECT_FALSE(tr->poll_goal(&goal)) << "a refused goal reached the controller";
  // Outside the 10 x 10 x 5 m map: not the transport's business.
  ps.header().frame_id("world");
  ps.pose().position().x(50.0);
  w->write(&ps);
  ASSERT_TRUE(wait_until([&] { return metric(*tr, "dds_goals_received") == 3; }));
  EXPECT_EQ(metric(*tr, "dds_goals_refused"), 2.0);
  ASSERT_TRUE(tr->poll_goal(&goal));
  EXPECT_DOUBLE_EQ(goal.position[0], 50.0);
  ps.pose().position().x(4.0);
  w->write(&ps);
  ASSERT_TRUE(wait_until([&] { return metric(*tr, "dds_goals_received") == 4; }));
  EXPECT_EQ(metric(*tr, "dds_goals_refused"), 2.0);
  ASSERT_TRUE(tr->poll_goal(&goal));
  EXPECT_DOUBLE_EQ(goal.position[0], 4.0);
  EXPECT_FALSE(tr->poll_goal(&goal)) << "a goal is delivered once";
  tr->stop();
}

TEST(DdsTransport, BadConfigurationIsAOneLineError) {
  PointDynamics dyn;
  mppi::InitContext ctx;
  ctx.instance = "transport";
  ctx.dynamics = &dyn;
  std::string err;
  auto tr = make_dds({{"domain_id", std::int64_t(48)}, {"profile_file", std::string("/nonexistent/profile.xml")}},
                     ctx, &err);
  EXPECT_FALSE(tr);
  EXPECT_NE(err.find("profile_file"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  err.clear();
  auto tr2 = make_dds({{"domain_id", std::int64_t(48)}, {"security", true},
                       {"security_identity_ca", std::string("/nonexistent/ca.pem")}}, ctx, &err);
  EXPECT_FALSE(tr2);
  EXPECT_NE(err.find("make_test_certs.sh"), std::string::npos) << err;
}

// ENU/FLU quaternion <-> the paper's ZXY Euler state, through the wire: the
// quadrotor plugin converts, the transport carries. States go out as
// odometry (odometry_from_state), cross DDS and come back as states.
TEST(DdsTransport, QuadrotorStateCrossesTheWireInZxyAngles) {
  static mppi::Registry registry;
  std::string err;
  auto dyn = registry.create_as<mppi::Dynamics>("quadrotor", mppi::PluginKind::kDynamics, &err);
  if (!dyn) GTEST_SKIP() << "quadrotor plugin not built: " << err;
  mppi::ParameterDeclarer d;
  dyn->declare_parameters(d);
  for (const auto& s : d.specs()) s->assign(s->default_value);
  mppi::InitContext dctx;
  dctx.instance = "dynamics";
  ASSERT_TRUE(dyn->init(dctx, &err)) << err;
  ASSERT_EQ(dyn->nx(), 12);
  mppi::InitContext ctx;
  ctx.dynamics = dyn.get();
  auto tr = make_dds({{"domain_id", std::int64_t(49)}, {"wait_for_state", 0.0}}, ctx);
  ASSERT_TRUE(tr);
  auto peer = make_peer(49);
  auto* w = peer->make_writer<msgs::Odometry_PubSubType>("odom", QosSpec{}, &err);
  ASSERT_TRUE(wait_until([&] { return matched_count(w) > 0; }));
  auto send_quat = [&](double t, std::array<double, 4> q) {
    mppi::OdometryData od;
    od.stamp = mppi::Stamp::from_seconds(t);
    od.orientation = q;
    msgs::Odometry_ m;
    mppi::dds::to_wire(od, &m);
    const double n0 = metric(*tr, "dds_odom_accepted");
    w->write(&m);
    EXPECT_TRUE(wait_until([&] { return metric(*tr, "dds_odom_accepted") > n0; }));
    return tr->latest_state();
  };
  // ENU yaw of 90 degrees (x forward turned to +y): psi = pi/2, no roll or pitch.
  const double h = std::sqrt(0.5);
  mppi::StateSample s = send_quat(1.0, {0, 0, h, h});
  ASSERT_NE(s.x, nullptr);
  EXPECT_NEAR(s.x[5], M_PI / 2, 1e-5);
  EXPECT_NEAR(s.x[3], 0.0, 1e-5);
  EXPECT_NEAR(s.x[4], 0.0, 1e-5);
  // A roll of 0.3 rad about the body x axis (FLU): phi = 0.3.
  s = send_quat(2.0, {std::sin(0.15), 0, 0, std::cos(0.15)});
  EXPECT_NEAR(s.x[3], 0.3, 1e-5);
  EXPECT_NEAR(s.x[4], 0.0, 1e-5);
  EXPECT_NEAR(s.x[5], 0.0, 1e-5);
  // General states round-trip: state -> odometry -> wire -> odometry -> state.
  const float cases[3][12] = {{1, 2, 3, 0.2f, -0.1f, 2.5f, 0.5f, -0.2f, 0.1f, 0.3f, -0.2f, 0.1f},
                              {-4, 0.5f, 7, -0.4f, 0.3f, -3.0f, 1.2f, 0.0f, -0.7f, 0.0f, 0.5f, -0.9f},
                              {0, 0, 1, 0.0f, 0.0f, 0.0f, 0, 0, 0, 0, 0, 0}};
  double t = 3.0;
  for (const auto& x : cases) {
    mppi::OdometryData od;
    ASSERT_TRUE(dyn->odometry_from_state(x, &od, &err)) << err;
    od.stamp = mppi::Stamp::from_seconds(t += 1.0);
    msgs::Odometry_ m;
    mppi::dds::to_wire(od, &m);
    const double n0 = metric(*tr, "dds_odom_accepted");
    w->write(&m);
    ASSERT_TRUE(wait_until([&] { return metric(*tr, "dds_odom_accepted") > n0; }));
    s = tr->latest_state();
    for (int i = 0; i < 12; ++i) EXPECT_NEAR(s.x[i], x[i], 2e-5) << "element " << i;
  }
  tr->stop();
}

// The optional map input: a PointCloud2 of occupied voxel centres marks its
// cells occupied in the controller's map; a cloud whose data size does not
// match row_step * height is dropped and counted.
TEST(DdsTransport, MapCloudMarksOccupiedCellsAndBadCloudsAreDropped) {
  PointDynamics dyn;
  mppi::GridGeometry g;
  g.size = {10, 10, 5};
  mppi::VoxelGrid grid(g, mppi::Cell::kFree);
  mppi::InitContext ctx;
  ctx.dynamics = &dyn;
  ctx.map = &grid;
  auto tr = make_dds({{"domain_id", std::int64_t(50)}, {"wait_for_state", 0.0}, {"map_topic", std::string("map")}}, ctx);
  ASSERT_TRUE(tr);
  auto peer = make_peer(50);
  std::string err;
  auto* w = peer->make_writer<sensor_msgs::msg::dds_::PointCloud2_PubSubType>("map", QosSpec{}, &err);
  ASSERT_TRUE(wait_until([&] { return matched_count(w) > 0; }));
  auto pc = xyz_cloud({{3.5f, 4.5f, 2.5f}, {7.2f, 1.1f, 0.3f}});
  auto bad = pc;
  bad.data().resize(20);  // data size != row_step * height
  w->write(&bad);
  w->write(&pc);
  ASSERT_TRUE(wait_until([&] { return metric(*tr, "dds_maps_received") == 2; }));
  EXPECT_EQ(metric(*tr, "dds_maps_dropped"), 1.0);
  EXPECT_EQ(grid.count(mppi::Cell::kOccupied), 0u) << "the map changes on the control thread only";
  tr->latest_state();  // applies the newest cloud
  EXPECT_EQ(grid.at(3, 4, 2), mppi::Cell::kOccupied);
  EXPECT_EQ(grid.at(7, 1, 0), mppi::Cell::kOccupied);
  EXPECT_EQ(grid.count(mppi::Cell::kOccupied), 2u);
  tr->stop();
}
