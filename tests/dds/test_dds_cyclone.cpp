// Interoperability with an independent DDS implementation: the dds transport
// (Fast DDS, fastddsgen types) and mppi_cyclone_peer (Cyclone DDS, idlc types
// from the same IDL) exchange Odometry and the command in both directions,
// over loopback only.
#include "dds_test_util.hpp"

using namespace mppi_test;

TEST(DdsCyclone, OdometryAndCommandBothDirections) {
  const int domain = 51;
  PointDynamics dyn;
  mppi::InitContext ctx;
  ctx.dynamics = &dyn;
  auto tr = make_dds({{"domain_id", std::int64_t(domain)}, {"wait_for_state", 0.0}}, ctx);
  ASSERT_TRUE(tr);
  Child peer("CYCLONEDDS_URI='" + cyclone_loopback_uri() + "' exec " MPPI_CYCLONE_PEER " " +
             std::to_string(domain) + " 8");
  ASSERT_TRUE(peer.started());
  // Cyclone -> Fast DDS: odometry decoded field by field.
  ASSERT_TRUE(wait_until([&] { return metric(*tr, "dds_odom_accepted") >= 3; }, 10.0))
      << "no odometry from the Cyclone peer; its output:\n" << peer.output();
  mppi::StateSample s = tr->latest_state();
  ASSERT_NE(s.x, nullptr);
  EXPECT_FLOAT_EQ(s.x[0], 1.0f);
  EXPECT_FLOAT_EQ(s.x[1], 2.5f);
  EXPECT_FLOAT_EQ(s.x[2], 1.5f);
  EXPECT_FLOAT_EQ(s.x[3], 0.25f);
  EXPECT_EQ(metric(*tr, "dds_dropped_frame"), 0.0);
  // Fast DDS -> Cyclone: the command; Cyclone echoes velocity[0] as x.
  const float u[4] = {321.5f, 1.f, 2.f, 3.f};
  mppi::CommandOut c;
  c.u = u;
  bool echoed = wait_until([&] {
    tr->send_command(c);
    tr->latest_state();
    const mppi::StateSample e = tr->latest_state();
    return e.x && e.x[0] == 321.5f;
  }, 10.0);
  EXPECT_TRUE(echoed) << "the Cyclone peer did not receive the command; its output:\n" << peer.output();
  EXPECT_TRUE(peer.output_contains("command 321.500 4")) << peer.output();
  tr->stop();
  EXPECT_EQ(peer.wait(), 0) << peer.output();
}
