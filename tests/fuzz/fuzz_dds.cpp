// libFuzzer target for the DDS reception path of the `dds` transport: bytes as
// they arrive in a sample's serialized payload (CDR encapsulation + XCDR1
// body) -> the generated PubSubType::deserialize Fast DDS calls on reception
// -> the conversion and validation functions of the mppi_dds library (mppi/dds/wire.hpp).
// The first input byte picks the topic type (the ones the transport
// subscribes to: odometry, goal, clock, map cloud, simulator diagnostics); the
// rest is the payload.
//   cmake -DMPPI_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ ...; build fuzz_dds
//   build-fuzz/tests/fuzz/fuzz_dds tests/fuzz/corpus/dds
// Invariants checked (a trap is a finding):
//  * deserialize (as registered by dds::Node) never throws, never reads
//    out of bounds (ASan), and a decoded message re-serializes to bytes that
//    decode to the same bytes again (round trip is stable);
//  * odometry_finite() accepts exactly the messages whose numbers are all
//    finite and whose quaternion norm is within 1 +- 0.1; finite_bits() agrees
//    with std::isfinite for every number received;
//  * odometry_wire_valid() accepts exactly a stamp with nanosec < 1e9 and
//    finite covariances; log_text() of a received frame id is bounded and
//    printable ASCII only.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "mppi/dds/participant.hpp"
#include "mppi/dds/wire.hpp"
#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "geometry_msgs/msg/PoseStampedPubSubTypes.h"
#include "mppi/log_text.hpp"
#include "nav_msgs/msg/OdometryPubSubTypes.h"
#include "rosgraph_msgs/msg/ClockPubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"

namespace {

using Payload = eprosima::fastrtps::rtps::SerializedPayload_t;

void check(bool ok) {
  if (!ok) __builtin_trap();
}

// Decodes like a DataReader of the dds transport does (through the type the
// node registers, SafePubSubType); false when the payload is refused. Any
// exception escaping here would escape Fast DDS's reception thread too.
template <class PubSubT, class Msg>
bool decode(const std::uint8_t* data, std::size_t size, Msg* msg) {
  Payload p(static_cast<std::uint32_t>(size));
  if (size) std::memcpy(p.data, data, size);
  p.length = static_cast<std::uint32_t>(size);
  mppi::dds::SafePubSubType<PubSubT> type;
  return type.deserialize(&p, msg);
}

// Serializes, decodes and serializes again: both byte strings must agree.
template <class PubSubT, class Msg>
void round_trip(Msg* msg) {
  PubSubT type;
  Payload a(type.getSerializedSizeProvider(msg)());
  check(type.serialize(msg, &a));
  Msg again;
  Payload copy(a.length);
  std::memcpy(copy.data, a.data, a.length);
  copy.length = a.length;
  check(type.deserialize(&copy, &again));
  Payload b(type.getSerializedSizeProvider(&again)());
  check(type.serialize(&again, &b));
  check(a.length == b.length && std::memcmp(a.data, b.data, a.length) == 0);
}

void check_finite_bits(double v) { check(mppi::dds::finite_bits(v) == std::isfinite(v)); }

void odometry(const std::uint8_t* data, std::size_t size) {
  nav_msgs::msg::dds_::Odometry_ m;
  if (!decode<nav_msgs::msg::dds_::Odometry_PubSubType>(data, size, &m)) return;
  round_trip<nav_msgs::msg::dds_::Odometry_PubSubType>(&m);
  mppi::OdometryData o;
  mppi::dds::from_wire(m, &o);
  check(o.frame_id == m.header().frame_id() && o.child_frame_id == m.child_frame_id());
  bool all_finite = true;
  auto scan = [&](const auto& a) {
    for (double v : a) {
      check_finite_bits(v);
      all_finite = all_finite && std::isfinite(v);
    }
  };
  scan(o.position);
  scan(o.orientation);
  scan(o.linear_velocity);
  scan(o.angular_velocity);
  const auto& q = o.orientation;
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const bool expected = all_finite && n > 0.9 && n < 1.1;
  std::string why;
  const bool ok = mppi::dds::odometry_finite(o, &why);
  check(ok == expected);
  check(ok || !why.empty());
  (void)o.stamp.seconds();
  // The transport's further checks: the stamp's nanosec and the covariances.
  bool cov_finite = true;
  for (double v : m.pose().covariance()) cov_finite = cov_finite && std::isfinite(v);
  for (double v : m.twist().covariance()) cov_finite = cov_finite && std::isfinite(v);
  const bool wire_ok = mppi::dds::odometry_wire_valid(m, &why);
  check(wire_ok == (m.header().stamp().nanosec() < 1000000000u && cov_finite));
  check(wire_ok || !why.empty());
  // A frame id from the network reaches a log line bounded and without
  // control characters.
  const std::string shown = mppi::log_text(m.header().frame_id());
  check(shown.size() <= 4 * mppi::kLogTextMaxBytes + 32);
  for (char c : shown) check(static_cast<unsigned char>(c) >= 0x20 && static_cast<unsigned char>(c) < 0x7f);
}

void goal(const std::uint8_t* data, std::size_t size) {
  geometry_msgs::msg::dds_::PoseStamped_ m;
  if (!decode<geometry_msgs::msg::dds_::PoseStamped_PubSubType>(data, size, &m)) return;
  round_trip<geometry_msgs::msg::dds_::PoseStamped_PubSubType>(&m);
  const auto& p = m.pose().position();
  check_finite_bits(p.x());
  check_finite_bits(p.y());
  check_finite_bits(p.z());
  const mppi::Stamp s = mppi::dds::from_wire(m.header().stamp());
  check(s.sec == m.header().stamp().sec() && s.nanosec == m.header().stamp().nanosec());
}

void clock(const std::uint8_t* data, std::size_t size) {
  rosgraph_msgs::msg::dds_::Clock_ m;
  if (!decode<rosgraph_msgs::msg::dds_::Clock_PubSubType>(data, size, &m)) return;
  round_trip<rosgraph_msgs::msg::dds_::Clock_PubSubType>(&m);
  const mppi::Stamp s = mppi::dds::from_wire(m.clock());
  check(std::isfinite(s.seconds()));
  // A stamp survives the conversion back to seconds and to the wire.
  builtin_interfaces::msg::dds_::Time_ t;
  mppi::dds::to_wire(s, &t);
  check(t.sec() == m.clock().sec() && t.nanosec() == m.clock().nanosec());
}

void cloud(const std::uint8_t* data, std::size_t size) {
  sensor_msgs::msg::dds_::PointCloud2_ m;
  if (!decode<sensor_msgs::msg::dds_::PointCloud2_PubSubType>(data, size, &m)) return;
  round_trip<sensor_msgs::msg::dds_::PointCloud2_PubSubType>(&m);
  // The sizes a receiver relies on come from the message, never from the
  // payload size: check what decoding guarantees.
  check(m.data().size() <= size);
  check(m.fields().size() <= size);
}

void diagnostics(const std::uint8_t* data, std::size_t size) {
  diagnostic_msgs::msg::dds_::DiagnosticArray_ m;
  if (!decode<diagnostic_msgs::msg::dds_::DiagnosticArray_PubSubType>(data, size, &m)) return;
  round_trip<diagnostic_msgs::msg::dds_::DiagnosticArray_PubSubType>(&m);
  check(m.status().size() <= size);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t which = data[0] % 5;
  ++data;
  --size;
  switch (which) {
    case 0: odometry(data, size); break;
    case 1: goal(data, size); break;
    case 2: clock(data, size); break;
    case 3: cloud(data, size); break;
    default: diagnostics(data, size); break;
  }
  return 0;
}
