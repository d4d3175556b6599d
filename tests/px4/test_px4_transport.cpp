// The px4 transport in one process, this test playing PX4's uXRCE-DDS
// topics on loopback: one-line configuration errors (odometry frame,
// normalisation that does not match the vehicle, a setpoint the vehicle
// cannot take), malformed vehicle_odometry samples refused and counted (NaN,
// zero quaternion, wrong frame enums, stale and out-of-order timestamps),
// vehicle_status mode changes followed, and the heartbeat only once odometry
// and status are valid; the generated types against bytes laid out from the
// .msg definitions. Waits are bounded polls on counters, not timings.
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <vector>

#include "dds/dds_test_util.hpp"
#include "mppi/px4/setpoints.hpp"
#include "mppi/px4/wire.hpp"

using namespace mppi_test;
namespace msg = px4_msgs::msg::dds_;

namespace {

// One registry for the whole test program: the plugin libraries stay loaded (as in tests/dds),
// so nothing Fast DDS keeps from a transport outlives its code.
mppi::Registry& shared_registry() {
  static mppi::Registry r;
  return r;
}

struct Fixture {
  mppi::Registry& registry = shared_registry();
  std::shared_ptr<mppi::Dynamics> dyn;
  std::string err;
  explicit Fixture(const std::string& dynamics = "quadrotor") {
    dyn = registry.create_as<mppi::Dynamics>(dynamics, mppi::PluginKind::kDynamics, &err);
    if (!dyn) return;
    mppi::ParameterDeclarer d;
    dyn->declare_parameters(d);
    for (const auto& s : d.specs()) s->assign(s->default_value);
    mppi::InitContext c;
    c.instance = "dynamics";
    if (!dyn->init(c, &err)) dyn.reset();
  }
  // The px4 transport with its defaults and `params`; null + *error when init fails.
  std::shared_ptr<mppi::Transport> make(const Params& params, std::string* error) {
    auto t = registry.create_as<mppi::Transport>("px4", mppi::PluginKind::kTransport, error);
    if (!t) return nullptr;
    mppi::ParameterDeclarer d;
    t->declare_parameters(d);
    for (const auto& s : d.specs()) s->assign(s->default_value);
    for (const auto& [k, v] : params) {
      const mppi::ParamSpec* s = d.find(k);
      if (!s) { *error = "no parameter " + k; return nullptr; }
      std::string why;
      if (!s->IsValid(v, &why)) { *error = k + ": " + why; return nullptr; }
      s->assign(v);
    }
    mppi::InitContext ctx;
    ctx.instance = "transport";
    ctx.dynamics = dyn.get();
    if (!t->init(ctx, error)) return nullptr;
    return t;
  }
};

void expect_one_line_error(Fixture& f, const Params& p, const std::string& words) {
  std::string error;
  auto t = f.make(p, &error);
  EXPECT_FALSE(t) << "accepted: " << words;
  EXPECT_NE(error.find(words), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
}

msg::VehicleOdometry_ odometry(std::uint64_t ts) {
  mppi::px4::Odometry o;
  o.timestamp = o.timestamp_sample = ts;
  o.position = {1, 2, -3};
  msg::VehicleOdometry_ m;
  mppi::px4::to_wire(o, &m);
  return m;
}

}  // namespace

TEST(Px4Transport, ConfigurationErrorsAreOneLine) {
  Fixture f;
  if (!f.dyn) GTEST_SKIP() << "quadrotor plugin not built: " << f.err;
  const Params base{{"domain_id", std::int64_t(88)}, {"wait_for_state", 0.0}};
  auto with = [&](Params p, const std::string& k, mppi::ParamValue v) {
    p[k] = std::move(v);
    return p;
  };
  expect_one_line_error(f, with(base, "odometry_frame", std::string("frd")), "odometry_frame 'frd' is not supported");
  expect_one_line_error(f, with(base, "velocity_frame", std::string("frd")), "velocity_frame 'frd'");
  // The hummingbird's rotors give 24.0 N: 30 N is not this vehicle's maximum.
  expect_one_line_error(f, with(base, "max_thrust", 30.0), "max_thrust 30.000000 N does not match the vehicle");
  expect_one_line_error(f, with(base, "max_torque", std::vector<double>{1.0, 1.0, 1.0}),
                        "max_torque[2] 1.000000 N m does not match the vehicle");
  expect_one_line_error(f, with(base, "max_torque", std::vector<double>{1.0, 1.0}), "max_torque needs 3 values");
  // PX4 takes no position setpoint from this controller: the choice is refused by the parameter itself.
  std::string error;
  EXPECT_FALSE(f.make(with(base, "setpoint", std::string("position")), &error));
  EXPECT_NE(error.find("setpoint"), std::string::npos) << error;
  // A vehicle without rotors (a double integrator) has no thrust or torque to normalise.
  Fixture toy("double_integrator");
  ASSERT_TRUE(toy.dyn) << toy.err;
  expect_one_line_error(toy, base, "setpoint 'thrust_torque' needs the vehicle's thrust and rotor limits");
  // The documented values are accepted (within normalisation_tolerance).
  auto ok = f.make(with(with(base, "max_thrust", 24.0), "max_torque", std::vector<double>{1.02, 1.02, 0.192}), &error);
  EXPECT_TRUE(ok) << error;
}

TEST(Px4Transport, MalformedOdometryRefusedAndCounted) {
  Fixture f;
  if (!f.dyn) GTEST_SKIP() << "quadrotor plugin not built: " << f.err;
  std::string error;
  auto tr = f.make({{"domain_id", std::int64_t(89)}, {"wait_for_state", 0.0}}, &error);
  ASSERT_TRUE(tr) << error;
  auto peer = make_peer(89, "px4_peer");
  auto* w = peer->make_writer_raw(mppi::px4::topic("", "fmu/out/vehicle_odometry"),
                                  new mppi::dds::SafePubSubType<msg::VehicleOdometry_PubSubType>(),
                                  mppi::px4::px4_writer_qos(), &error);
  auto* ws = peer->make_writer_raw(mppi::px4::topic("", "fmu/out/vehicle_status_v1"),
                                   new mppi::dds::SafePubSubType<msg::VehicleStatus_PubSubType>(),
                                   mppi::px4::px4_writer_qos(), &error);
  ASSERT_TRUE(w && ws) << error;
  ASSERT_TRUE(wait_until([&] { return matched_count(w) > 0 && matched_count(ws) > 0; }));
  auto send = [&](const msg::VehicleOdometry_& m, const char* counter) {
    const double before = metric(*tr, counter);
    // Best effort: write again until counted (the reader may match a moment after the writer).
    return wait_until([&] {
      w->write(const_cast<msg::VehicleOdometry_*>(&m));
      return metric(*tr, counter) > before;
    }, 10.0);
  };
  // A valid sample: NED position (1, 2, -3) -> ENU (2, 1, 3), level facing north -> yaw +90 deg.
  ASSERT_TRUE(send(odometry(1000000), "px4_odom_accepted"));
  const mppi::StateSample s = tr->latest_state();
  ASSERT_TRUE(s.x);
  EXPECT_NEAR(s.x[0], 2.0, 1e-6);
  EXPECT_NEAR(s.x[1], 1.0, 1e-6);
  EXPECT_NEAR(s.x[2], 3.0, 1e-6);
  EXPECT_NEAR(s.x[5], M_PI / 2, 1e-6);

  const float nan = std::numeric_limits<float>::quiet_NaN();
  msg::VehicleOdometry_ m = odometry(1100000);
  m.position()[0] = nan;
  EXPECT_TRUE(send(m, "px4_odom_dropped_nan"));
  m = odometry(1100000);
  m.q()[0] = nan;
  EXPECT_TRUE(send(m, "px4_odom_dropped_nan"));
  m = odometry(1100000);
  m.q() = {0, 0, 0, 0};
  EXPECT_TRUE(send(m, "px4_odom_dropped_quaternion"));
  m = odometry(1100000);
  m.pose_frame(mppi::px4::kPoseFrameFrd);
  EXPECT_TRUE(send(m, "px4_odom_dropped_frame"));
  m = odometry(1100000);
  m.velocity_frame(mppi::px4::kVelocityFrameFrd);
  EXPECT_TRUE(send(m, "px4_odom_dropped_frame"));
  m = odometry(1100000);
  m.velocity_frame(9);
  EXPECT_TRUE(send(m, "px4_odom_dropped_frame"));
  m = odometry(3000000);
  m.timestamp_sample(1000000);  // a 2 s old sample (max_sample_age 0.5 s)
  EXPECT_TRUE(send(m, "px4_odom_dropped_stale"));
  m = odometry(0);  // no stamp (outside lock-step)
  EXPECT_TRUE(send(m, "px4_odom_dropped_stale"));
  EXPECT_TRUE(send(odometry(900000), "px4_odom_dropped_out_of_order"));
  EXPECT_EQ(metric(*tr, "px4_odom_accepted"), 1.0);
  EXPECT_TRUE(send(odometry(1200000), "px4_odom_accepted"));

  // vehicle_status: each change of arming or navigation state is counted (and logged).
  auto status = [&](std::uint8_t arming, std::uint8_t nav, double want) {
    mppi::px4::Status st;
    st.arming_state = arming;
    st.nav_state = nav;
    msg::VehicleStatus_ sm;
    mppi::px4::to_wire(st, 1200000, &sm);
    return wait_until([&] {
      ws->write(&sm);
      return metric(*tr, "px4_mode_changes") >= want;
    });
  };
  // Armed in hold (not Offboard), then disarmed: the transport was never in control (in Offboard
  // it may be, depending on when its heartbeat tick falls between the two samples).
  EXPECT_TRUE(status(mppi::px4::kArmingStateArmed, mppi::px4::kNavStateAutoLoiter, 1.0));
  EXPECT_TRUE(status(mppi::px4::kArmingStateDisarmed, mppi::px4::kNavStateAutoLoiter, 2.0));
  EXPECT_EQ(metric(*tr, "px4_disarmed_in_flight"), 0.0) << "never in control: no setpoint went out";
  EXPECT_EQ(metric(*tr, "px4_setpoints"), 0.0);
  EXPECT_EQ(metric(*tr, "px4_vehicle_commands"), 0.0) << "arm and set_offboard are off by default";
  tr->stop();
}

// Over the wire: the heartbeat starts only with valid odometry and status and
// names the setpoint stream; thrust and torque setpoints go out only while
// PX4 reports armed and Offboard, normalised (hover: -m g / max_thrust along
// FRD z); a failsafe command switches to the hover fallback.
TEST(Px4Transport, HeartbeatAndSetpointsOnTheWire) {
  Fixture f;
  if (!f.dyn) GTEST_SKIP() << "quadrotor plugin not built: " << f.err;
  std::string error;
  auto tr = f.make({{"domain_id", std::int64_t(90)}, {"wait_for_state", 0.0}, {"odom_timeout", 1.0}}, &error);
  ASSERT_TRUE(tr) << error;
  // The listeners outlive the peer's readers (declared before it).
  Collector<msg::OffboardControlMode_> hb;
  Collector<msg::VehicleThrustSetpoint_> thrust;
  Collector<msg::VehicleTorqueSetpoint_> torque;
  auto peer = make_peer(90, "px4_peer");
  const auto in_qos = mppi::px4::reader_qos();
  auto* w = peer->make_writer_raw(mppi::px4::topic("", "fmu/out/vehicle_odometry"),
                                  new mppi::dds::SafePubSubType<msg::VehicleOdometry_PubSubType>(),
                                  mppi::px4::px4_writer_qos(), &error);
  auto* ws = peer->make_writer_raw(mppi::px4::topic("", "fmu/out/vehicle_status_v1"),
                                   new mppi::dds::SafePubSubType<msg::VehicleStatus_PubSubType>(),
                                   mppi::px4::px4_writer_qos(), &error);
  auto* rh = peer->make_reader_raw(mppi::px4::topic("", "fmu/in/offboard_control_mode"),
                                   new mppi::dds::SafePubSubType<msg::OffboardControlMode_PubSubType>(), in_qos, &hb,
                                   &error);
  auto* rt = peer->make_reader_raw(mppi::px4::topic("", "fmu/in/vehicle_thrust_setpoint"),
                                   new mppi::dds::SafePubSubType<msg::VehicleThrustSetpoint_PubSubType>(), in_qos,
                                   &thrust, &error);
  auto* rq = peer->make_reader_raw(mppi::px4::topic("", "fmu/in/vehicle_torque_setpoint"),
                                   new mppi::dds::SafePubSubType<msg::VehicleTorqueSetpoint_PubSubType>(), in_qos,
                                   &torque, &error);
  ASSERT_TRUE(w && ws && rh && rt && rq) << error;
  ASSERT_TRUE(wait_until([&] {
    return matched_count(w) > 0 && matched_count(ws) > 0 && matched_count(rh) > 0 && matched_count(rt) > 0;
  }));
  auto status = [&](std::uint8_t arming, std::uint8_t nav) {
    mppi::px4::Status st;
    st.arming_state = arming;
    st.nav_state = nav;
    msg::VehicleStatus_ sm;
    mppi::px4::to_wire(st, 1, &sm);
    ws->write(&sm);
  };
  std::vector<float> u(f.dyn->nu());
  f.dyn->nominal_control(u.data());
  mppi::CommandOut cmd;
  cmd.u = u.data();
  std::uint64_t ts = 1000000;
  auto tick = [&](bool failsafe) {  // odometry, then a command, as a control cycle does
    msg::VehicleOdometry_ m = odometry(ts += 20000);
    w->write(&m);
    cmd.failsafe = failsafe;
    tr->send_command(cmd);
  };
  // Disarmed in AUTO_LOITER: the heartbeat starts (so that a pilot can switch), no setpoint.
  ASSERT_TRUE(wait_until([&] {
    status(mppi::px4::kArmingStateDisarmed, mppi::px4::kNavStateAutoLoiter);
    tick(false);
    return hb.count.load() > 0;
  }));
  const msg::OffboardControlMode_ h = hb.get();
  EXPECT_TRUE(h.thrust_and_torque());
  EXPECT_FALSE(h.position() || h.velocity() || h.acceleration() || h.attitude() || h.body_rate() ||
               h.direct_actuator());
  EXPECT_GT(h.timestamp(), 0u);
  EXPECT_EQ(thrust.count.load(), 0);
  EXPECT_EQ(metric(*tr, "px4_setpoints"), 0.0);
  // Armed and in Offboard: setpoints.
  ASSERT_TRUE(wait_until([&] {
    status(mppi::px4::kArmingStateArmed, mppi::px4::kNavStateOffboard);
    tick(false);
    return thrust.count.load() > 0 && torque.count.load() > 0;
  }));
  mppi::px4::VehicleLimits lim;
  ASSERT_TRUE(mppi::px4::probe_limits(*f.dyn, &lim, &error)) << error;
  const msg::VehicleThrustSetpoint_ th = thrust.get();
  EXPECT_NEAR(th.xyz()[0], 0.f, 1e-6);
  EXPECT_NEAR(th.xyz()[1], 0.f, 1e-6);
  EXPECT_NEAR(th.xyz()[2], -lim.hover_thrust / lim.max_thrust, 1e-5);
  EXPECT_NEAR(th.xyz()[2], -0.716 * 9.81 / 24.0128, 1e-3);
  const msg::VehicleTorqueSetpoint_ tq = torque.get();  // xyz() refers into the sample: keep it
  for (float v : tq.xyz()) EXPECT_NEAR(v, 0.f, 1e-6);
  EXPECT_EQ(th.timestamp(), tq.timestamp());
  // A failsafe command: the hover fallback (counted once), setpoints go on.
  const int before = thrust.count.load();
  ASSERT_TRUE(wait_until([&] {
    status(mppi::px4::kArmingStateArmed, mppi::px4::kNavStateOffboard);
    tick(true);
    return metric(*tr, "px4_fallback_setpoints") > 0 && thrust.count.load() > before;
  }));
  EXPECT_EQ(metric(*tr, "px4_fallbacks"), 1.0);
  EXPECT_EQ(metric(*tr, "px4_optimizer_failures"), 1.0);
  EXPECT_EQ(metric(*tr, "px4_vehicle_commands"), 0.0);
  tr->stop();
}

// The generated types decode bytes laid out from the px4_msgs .msg files by
// an independent encoder (tests/fuzz/make_px4_corpus.py, the fuzzer's seeds):
// the IDL's field order and types match the definitions.
TEST(Px4Transport, IdlMatchesTheMessageDefinitions) {
  auto load = [](const std::string& name) {
    std::ifstream f(std::string(MPPI_TEST_SOURCE_DIR) + "/tests/fuzz/corpus/px4/" + name, std::ios::binary);
    std::vector<char> b((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    EXPECT_GT(b.size(), 1u) << name;
    eprosima::fastrtps::rtps::SerializedPayload_t p(static_cast<std::uint32_t>(b.size()));
    if (b.size() > 1) std::memcpy(p.data, b.data() + 1, b.size() - 1);  // first byte: the fuzzer's selector
    p.length = static_cast<std::uint32_t>(b.size() > 0 ? b.size() - 1 : 0);
    return p;
  };
  {
    auto p = load("odometry.bin");
    msg::VehicleOdometry_ m;
    mppi::dds::SafePubSubType<msg::VehicleOdometry_PubSubType> t;
    ASSERT_TRUE(t.deserialize(&p, &m));
    EXPECT_EQ(m.timestamp(), 1000000u);
    EXPECT_EQ(m.timestamp_sample(), 1000000u);
    EXPECT_EQ(m.pose_frame(), 1);
    EXPECT_EQ(m.position(), (std::array<float, 3>{1, 2, -3}));
    EXPECT_EQ(m.q(), (std::array<float, 4>{1, 0, 0, 0}));
    EXPECT_EQ(m.velocity_frame(), 1);
    EXPECT_EQ(m.velocity(), (std::array<float, 3>{0.5f, 0, 0}));
    EXPECT_EQ(m.angular_velocity(), (std::array<float, 3>{0, 0.1f, 0}));
  }
  {
    auto p = load("status_failsafe.bin");
    msg::VehicleStatus_ m;
    mppi::dds::SafePubSubType<msg::VehicleStatus_PubSubType> t;
    ASSERT_TRUE(t.deserialize(&p, &m));
    EXPECT_EQ(m.arming_state(), 2);
    EXPECT_EQ(m.nav_state(), 14);
    EXPECT_EQ(m.vehicle_type(), 1);
    EXPECT_TRUE(m.failsafe());
    EXPECT_FALSE(m.pre_flight_checks_pass());
  }
  {
    auto p = load("command_offboard.bin");
    msg::VehicleCommand_ m;
    mppi::dds::SafePubSubType<msg::VehicleCommand_PubSubType> t;
    ASSERT_TRUE(t.deserialize(&p, &m));
    EXPECT_EQ(m.command(), 176u);
    EXPECT_EQ(m.param1(), 1.f);
    EXPECT_EQ(m.param2(), 6.f);
    EXPECT_EQ(m.target_system(), 1);
    EXPECT_EQ(m.source_component(), 1);
    EXPECT_TRUE(m.from_external());
  }
  {
    auto p = load("ack_denied.bin");
    msg::VehicleCommandAck_ m;
    mppi::dds::SafePubSubType<msg::VehicleCommandAck_PubSubType> t;
    ASSERT_TRUE(t.deserialize(&p, &m));
    EXPECT_EQ(m.command(), 176u);
    EXPECT_EQ(m.result(), 2);
    EXPECT_EQ(m.target_component(), 1);
    EXPECT_TRUE(m.from_external());
  }
}
