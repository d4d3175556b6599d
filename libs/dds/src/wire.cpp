// wire.cpp - see mppi/dds/wire.hpp.
#include "mppi/dds/wire.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>

#include "actuator_msgs/msg/Actuators.h"
#include "geometry_msgs/msg/WrenchStamped.h"
#include "nav_msgs/msg/Odometry.h"

namespace mppi {
namespace dds {

void to_wire(const Stamp& in, builtin_interfaces::msg::dds_::Time_* out) {
  out->sec(in.sec);
  out->nanosec(in.nanosec);
}
Stamp from_wire(const builtin_interfaces::msg::dds_::Time_& in) {
  Stamp s;
  s.sec = in.sec();
  s.nanosec = in.nanosec();
  return s;
}

void to_wire(const OdometryData& in, nav_msgs::msg::dds_::Odometry_* out) {
  to_wire(in.stamp, &out->header().stamp());
  out->header().frame_id(in.frame_id);
  out->child_frame_id(in.child_frame_id);
  auto& p = out->pose().pose();
  p.position().x(in.position[0]);
  p.position().y(in.position[1]);
  p.position().z(in.position[2]);
  p.orientation().x(in.orientation[0]);
  p.orientation().y(in.orientation[1]);
  p.orientation().z(in.orientation[2]);
  p.orientation().w(in.orientation[3]);
  auto& t = out->twist().twist();
  t.linear().x(in.linear_velocity[0]);
  t.linear().y(in.linear_velocity[1]);
  t.linear().z(in.linear_velocity[2]);
  t.angular().x(in.angular_velocity[0]);
  t.angular().y(in.angular_velocity[1]);
  t.angular().z(in.angular_velocity[2]);
}

void from_wire(const nav_msgs::msg::dds_::Odometry_& in, OdometryData* out) {
  out->stamp = from_wire(in.header().stamp());
  out->frame_id = in.header().frame_id();
  out->child_frame_id = in.child_frame_id();
  const auto& p = in.pose().pose();
  out->position = {p.position().x(), p.position().y(), p.position().z()};
  out->orientation = {p.orientation().x(), p.orientation().y(), p.orientation().z(), p.orientation().w()};
  const auto& t = in.twist().twist();
  out->linear_velocity = {t.linear().x(), t.linear().y(), t.linear().z()};
  out->angular_velocity = {t.angular().x(), t.angular().y(), t.angular().z()};
}

void to_wire(const ActuatorsData& in, actuator_msgs::msg::dds_::Actuators_* out) {
  to_wire(in.stamp, &out->header().stamp());
  out->header().frame_id("base_link");
  out->position().clear();
  out->velocity() = in.velocity;
  out->normalized() = in.normalized;
}
void from_wire(const actuator_msgs::msg::dds_::Actuators_& in, ActuatorsData* out) {
  out->stamp = from_wire(in.header().stamp());
  out->velocity = in.velocity();
  out->normalized = in.normalized();
}
void to_wire(const WrenchData& in, geometry_msgs::msg::dds_::WrenchStamped_* out) {
  to_wire(in.stamp, &out->header().stamp());
  out->header().frame_id(in.frame_id);
  auto& w = out->wrench();
  w.force().x(in.force[0]);
  w.force().y(in.force[1]);
  w.force().z(in.force[2]);
  w.torque().x(in.torque[0]);
  w.torque().y(in.torque[1]);
  w.torque().z(in.torque[2]);
}
void from_wire(const geometry_msgs::msg::dds_::WrenchStamped_& in, WrenchData* out) {
  out->stamp = from_wire(in.header().stamp());
  out->frame_id = in.header().frame_id();
  const auto& w = in.wrench();
  out->force = {w.force().x(), w.force().y(), w.force().z()};
  out->torque = {w.torque().x(), w.torque().y(), w.torque().z()};
}

bool finite_bits(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return ((b >> 52) & 0x7ff) != 0x7ff;
}

bool stamp_valid(const builtin_interfaces::msg::dds_::Time_& t) { return t.nanosec() < 1000000000u; }

bool odometry_wire_valid(const nav_msgs::msg::dds_::Odometry_& m, std::string* why) {
  if (!stamp_valid(m.header().stamp())) {
    if (why) *why = "header.stamp.nanosec " + std::to_string(m.header().stamp().nanosec()) + " is not below 1e9";
    return false;
  }
  for (double v : m.pose().covariance())
    if (!finite_bits(v)) {
      if (why) *why = "NaN or infinite pose covariance";
      return false;
    }
  for (double v : m.twist().covariance())
    if (!finite_bits(v)) {
      if (why) *why = "NaN or infinite twist covariance";
      return false;
    }
  return true;
}

bool odometry_finite(const OdometryData& o, std::string* why) {
  auto all = [](const auto& a) {
    for (double v : a) if (!finite_bits(v)) return false;
    return true;
  };
  if (!all(o.position) || !all(o.orientation) || !all(o.linear_velocity) || !all(o.angular_velocity)) {
    if (why) *why = "NaN or infinite value";
    return false;
  }
  const double n = std::sqrt(o.orientation[0] * o.orientation[0] + o.orientation[1] * o.orientation[1] +
                             o.orientation[2] * o.orientation[2] + o.orientation[3] * o.orientation[3]);
  if (!(n > 0.9 && n < 1.1)) {
    if (why) *why = "quaternion not normalised (norm " + std::to_string(n) + ")";
    return false;
  }
  return true;
}

}  // namespace dds
}  // namespace mppi
