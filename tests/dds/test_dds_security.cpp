// DDS-Security (Fast DDS builtin plugins): with security on, a participant
// with credentials exchanges data with the transport, one without can neither
// read the command topic nor inject odometry. Loopback only.
#include <cstdlib>
#include <filesystem>

#include "actuator_msgs/msg/ActuatorsPubSubTypes.h"
#include "dds_test_util.hpp"
#include "nav_msgs/msg/OdometryPubSubTypes.h"

using namespace mppi_test;
using mppi::dds::QosSpec;
namespace fs = std::filesystem;

namespace {

std::string make_certs() {
  const fs::path dir = fs::path(MPPI_TEST_BINARY_DIR) / "tests" / "dds_certs";
  const std::string cmd = std::string(MPPI_TEST_SOURCE_DIR) + "/scripts/make_test_certs.sh " + dir.string() +
                          " controller sim > " + (dir.string() + ".log") + " 2>&1";
  fs::create_directories(dir);
  if (std::system(cmd.c_str()) != 0) return "";
  return dir.string();
}

mppi::dds::SecurityOptions creds(const std::string& dir, const std::string& name) {
  mppi::dds::SecurityOptions s;
  s.enabled = true;
  s.identity_ca = dir + "/ca.pem";
  s.identity_certificate = dir + "/" + name + ".pem";
  s.private_key = dir + "/" + name + ".key";
  s.permissions_ca = dir + "/ca.pem";
  s.governance = dir + "/governance.p7s";
  s.permissions = dir + "/permissions.p7s";
  return s;
}

nav_msgs::msg::dds_::Odometry_ odom(double t, double x) {
  mppi::OdometryData d;
  d.stamp = mppi::Stamp::from_seconds(t);
  d.position = {x, 0, 1};
  nav_msgs::msg::dds_::Odometry_ m;
  mppi::dds::to_wire(d, &m);
  return m;
}

}  // namespace

TEST(DdsSecurity, OnlyAuthenticatedParticipantsReadAndWrite) {
  const std::string dir = make_certs();
  if (dir.empty()) GTEST_SKIP() << "scripts/make_test_certs.sh failed (is openssl installed?)";
  const int domain = 61;
  PointDynamics dyn;
  mppi::InitContext ctx;
  ctx.dynamics = &dyn;
  auto tr = make_dds({{"domain_id", std::int64_t(domain)}, {"wait_for_state", 0.0}, {"security", true},
                      {"security_identity_ca", dir + "/ca.pem"}, {"security_certificate", dir + "/controller.pem"},
                      {"security_private_key", dir + "/controller.key"}, {"security_permissions_ca", dir + "/ca.pem"},
                      {"security_governance", dir + "/governance.p7s"},
                      {"security_permissions", dir + "/permissions.p7s"}},
                     ctx);
  ASSERT_TRUE(tr);

  // The intruder: same domain, no credentials.
  mppi::dds::NodeOptions io;
  io.domain_id = domain;
  io.node_name = "intruder";
  std::string err;
  auto intruder = mppi::dds::Node::create(io, &err);
  ASSERT_TRUE(intruder) << err;
  Collector<actuator_msgs::msg::dds_::Actuators_> stolen;
  auto* iw = intruder->make_writer<nav_msgs::msg::dds_::Odometry_PubSubType>("odom", QosSpec{}, &err);
  auto* ir = intruder->make_reader<actuator_msgs::msg::dds_::Actuators_PubSubType>("command/motor_speed", QosSpec{},
                                                                                    &stolen, &err);
  ASSERT_TRUE(iw && ir) << err;

  // The legitimate simulator.
  mppi::dds::NodeOptions so;
  so.domain_id = domain;
  so.node_name = "sim";
  so.security = creds(dir, "sim");
  auto sim = mppi::dds::Node::create(so, &err);
  ASSERT_TRUE(sim) << err;
  Collector<actuator_msgs::msg::dds_::Actuators_> cmd;
  auto* sw = sim->make_writer<nav_msgs::msg::dds_::Odometry_PubSubType>("odom", QosSpec{}, &err);
  auto* sr = sim->make_reader<actuator_msgs::msg::dds_::Actuators_PubSubType>("command/motor_speed", QosSpec{},
                                                                               &cmd, &err);
  ASSERT_TRUE(sw && sr) << err;

  // Secure discovery and matching work for the authenticated pair.
  ASSERT_TRUE(wait_until([&] { return matched_count(sw) > 0 && matched_count(sr) > 0; }, 15.0))
      << "the authenticated participants did not match";
  auto good = odom(1.0, 3.0);
  sw->write(&good);
  ASSERT_TRUE(wait_until([&] { return metric(*tr, "dds_odom_accepted") >= 1; }));
  EXPECT_FLOAT_EQ(tr->latest_state().x[0], 3.0f);
  const float u[4] = {111.f, 2.f, 3.f, 4.f};
  mppi::CommandOut c;
  c.u = u;
  ASSERT_TRUE(wait_until([&] {
    tr->send_command(c);
    return cmd.count.load() > 0;
  }));
  EXPECT_DOUBLE_EQ(cmd.get().velocity()[0], 111.0);

  // The intruder: its odometry never reaches the controller, it never reads a command.
  const double accepted_before = metric(*tr, "dds_odom_received");
  for (int i = 0; i < 50; ++i) {
    auto bad = odom(100.0 + i, -42.0);
    iw->write(&bad);
    tr->send_command(c);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(metric(*tr, "dds_odom_received"), accepted_before) << "unauthenticated odometry reached the controller";
  EXPECT_FLOAT_EQ(tr->latest_state().x[0], 3.0f);
  EXPECT_EQ(stolen.count.load(), 0) << "an unauthenticated participant read the command";
  EXPECT_EQ(matched_count(iw), 0) << "the intruder's writer matched the secure reader";
  EXPECT_GT(cmd.count.load(), 10) << "the legitimate reader kept receiving meanwhile";
  tr->stop();
}
