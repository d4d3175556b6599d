// libFuzzer target for the PX4 reception paths: bytes as they arrive in a
// sample's serialized payload (CDR encapsulation + XCDR1 body) -> the
// generated px4_msgs deserialize (through SafePubSubType, as the readers
// register it) -> mppi_px4's conversions and logic. The first input byte
// picks the type: 0 VehicleOdometry, 1 VehicleStatus, 2 VehicleCommandAck
// (the px4 transport's inputs), 3 OffboardControlMode, 4 VehicleThrustSetpoint,
// 5 ActuatorMotors, 6 VehicleCommand (mppi_sim --px4's inputs).
//   cmake -DMPPI_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ ...; build fuzz_px4
//   build-fuzz/tests/fuzz/fuzz_px4 tests/fuzz/corpus/px4
// Invariants (a trap is a finding):
//  * deserialize never throws or reads out of bounds;
//  * odometry_to_ros accepts a sample only with pose frame NED, velocity
//    frame NED or BODY_FRD, every number finite and |q| within 1 +- 0.1, and
//    then gives finite numbers and a unit quaternion; a refusal has a
//    one-line reason;
//  * the Offboard logic and the vehicle simulation take any status, ack,
//    heartbeat and command without crashing; de-normalised setpoints and
//    rotor speeds are finite and within the vehicle's limits for finite input.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "mppi/px4/frames.hpp"
#include "mppi/px4/offboard.hpp"
#include "mppi/px4/setpoints.hpp"
#include "mppi/px4/vehicle.hpp"
#include "mppi/px4/wire.hpp"

namespace {

namespace msg = px4_msgs::msg::dds_;
using Payload = eprosima::fastrtps::rtps::SerializedPayload_t;

void check(bool ok) {
  if (!ok) __builtin_trap();
}

template <class PubSubT, class Msg>
bool decode(const std::uint8_t* data, std::size_t size, Msg* m) {
  Payload p(static_cast<std::uint32_t>(size));
  if (size) std::memcpy(p.data, data, size);
  p.length = static_cast<std::uint32_t>(size);
  mppi::dds::SafePubSubType<PubSubT> type;
  return type.deserialize(&p, m);
}

bool finite3(const std::array<double, 3>& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

mppi::px4::VehicleLimits limits() {
  mppi::px4::VehicleLimits l;
  l.hover_thrust = 7.0;
  l.max_thrust = 24.0;
  l.max_torque = {1.0, 1.0, 0.2};
  l.max_rotor_speed = 838.0;
  l.rotors = 4;
  return l;
}

void odometry(const std::uint8_t* d, std::size_t n) {
  msg::VehicleOdometry_ m;
  if (!decode<msg::VehicleOdometry_PubSubType>(d, n, &m)) return;
  mppi::px4::Odometry o;
  mppi::px4::from_wire(m, &o);
  mppi::OdometryData out;
  std::string why;
  const mppi::px4::OdometryError e = mppi::px4::odometry_to_ros(o, &out, &why);
  bool finite = true;
  for (float v : o.position) finite = finite && std::isfinite(v);
  for (float v : o.q) finite = finite && std::isfinite(v);
  for (float v : o.velocity) finite = finite && std::isfinite(v);
  for (float v : o.angular_velocity) finite = finite && std::isfinite(v);
  double qn = 0;
  for (float v : o.q) qn += double(v) * v;
  qn = std::sqrt(qn);
  const bool frames = o.pose_frame == mppi::px4::kPoseFrameNed &&
                      (o.velocity_frame == mppi::px4::kVelocityFrameNed ||
                       o.velocity_frame == mppi::px4::kVelocityFrameBodyFrd);
  const bool expected = frames && finite && std::fabs(qn - 1.0) <= 0.1;
  check((e == mppi::px4::OdometryError::kNone) == expected);
  if (e == mppi::px4::OdometryError::kNone) {
    check(finite3(out.position) && finite3(out.linear_velocity) && finite3(out.angular_velocity));
    const auto& q = out.orientation;
    check(std::fabs(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] - 1.0) < 1e-9);
  } else {
    check(!why.empty() && why.find('\n') == std::string::npos);
  }
}

mppi::px4::Offboard& logic() {
  static mppi::px4::OffboardConfig c = [] {
    mppi::px4::OffboardConfig k;
    k.arm = k.set_offboard = true;
    return k;
  }();
  static mppi::px4::Offboard o(c);
  return o;
}

mppi::px4::VehicleSim& vehicle() {
  static mppi::px4::VehicleSim v(mppi::px4::VehicleConfig{});
  return v;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t sel = data[0] % 7;
  const std::uint8_t* d = data + 1;
  const std::size_t n = size - 1;
  static double t = 0.0;
  t += 0.02;
  switch (sel) {
    case 0:
      odometry(d, n);
      break;
    case 1: {
      msg::VehicleStatus_ m;
      if (!decode<msg::VehicleStatus_PubSubType>(d, n, &m)) break;
      mppi::px4::Status s;
      mppi::px4::from_wire(m, &s);
      logic().on_odometry(t);
      logic().on_status(mppi::px4::to_seconds(m.timestamp()), s);
      const mppi::px4::Decision dec = logic().step(t, true, false);
      check(dec.command_count >= 0 && dec.command_count <= 2);
      check(mppi::px4::nav_state_name(s.nav_state).size() < 32);
      break;
    }
    case 2: {
      msg::VehicleCommandAck_ m;
      if (!decode<msg::VehicleCommandAck_PubSubType>(d, n, &m)) break;
      logic().on_ack(m.command(), m.result());
      break;
    }
    case 3: {
      msg::OffboardControlMode_ m;
      if (!decode<msg::OffboardControlMode_PubSubType>(d, n, &m)) break;
      mppi::px4::ControlModeFlags f;
      mppi::px4::from_wire(m, &f);
      vehicle().on_heartbeat(mppi::px4::to_seconds(m.timestamp()), f);
      (void)vehicle().step(t);
      break;
    }
    case 4: {
      msg::VehicleThrustSetpoint_ m;
      if (!decode<msg::VehicleThrustSetpoint_PubSubType>(d, n, &m)) break;
      const mppi::WrenchData w = mppi::px4::denormalise_wrench(m.xyz(), m.xyz(), limits());
      const bool in_finite = std::isfinite(m.xyz()[0]) && std::isfinite(m.xyz()[1]) && std::isfinite(m.xyz()[2]);
      if (in_finite) check(finite3(w.force) && finite3(w.torque));
      break;
    }
    case 5: {
      msg::ActuatorMotors_ m;
      if (!decode<msg::ActuatorMotors_PubSubType>(d, n, &m)) break;
      for (double w : mppi::px4::rotor_speeds_from_motors(m.control(), limits()))
        check(std::isfinite(w) && w >= 0.0 && w <= limits().max_rotor_speed);
      break;
    }
    case 6: {
      msg::VehicleCommand_ m;
      if (!decode<msg::VehicleCommand_PubSubType>(d, n, &m)) break;
      const std::uint8_t r = vehicle().on_command(t, m.command(), m.param1(), m.param2());
      check(r <= mppi::px4::kResultInProgress);
      break;
    }
  }
  return 0;
}
